"""Run kinds: one module per kind of engine run (its template, its files, study -> RunSpec,
folder -> metrics), found by `bionic.kinds.registry`.  Adding a kind is adding a module here
(defining `KIND`) and its template; nothing else branches on the kind."""
