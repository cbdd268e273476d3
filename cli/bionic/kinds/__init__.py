"""Run kinds: one module per kind of engine run (its template, its files, study -> RunSpec,
folder -> metrics), found by `bionic.kinds.registry`.  Adding a kind is adding a module here
(defining `KIND`) and its template; a sliding variant subclasses `sliding.SlidingKind` and
overrides its hooks (extra atom types, atoms, drive, additions), its template extending or
including the shared sliding blocks.  The machinery (runner, registry, commands) never branches on
a kind; what names one: `workflows.doe.DESIGN_KIND` (the kind a design runs) and the grit effect
of `reconcile` (`reconcile.effects` runs measured sliding rows as ``sliding_grit``;
`reconcile.simulate` adds the grains' three-body wear when a run has grit metrics)."""
