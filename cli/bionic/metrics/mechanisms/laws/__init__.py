"""One module per wear law; each builds its `registry.WearLaw` and registers it on import.

A new wear law = one module here (the registry imports every module of this package)."""
