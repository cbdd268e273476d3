"""The engine layer: how to launch LIGGGHTS (profile), a run folder (run), many runs (executors),
the one run loop (runner).  Import the submodules; this package imports nothing (start-up)."""
