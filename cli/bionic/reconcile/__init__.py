"""Reconcile simulation with measurement (`bionic reconcile`).

measured.py  the measured-data CSV: schema, validation, replicates -> observations
effects.py   the effect library: named physical extensions of the model with a prior range
simulate.py  row studies, run specs, response values of done runs (the model's predictions)
stats.py     residuals, significance, trend tests, candidate fits, BIC/AICc, LOO, LR/F tests,
             ambiguity and the decision of one step
scales.py    scale (nuisance) parameters the measurement calibrates (the wear coefficient K)
selection.py forward selection of effects, joint refits and the verdict on the re-simulated model
discrepancy.py  laws of what the library leaves (power / linear / two levels per condition)
confusion.py the measured confusion matrix (noisy replicates on cached runs)
workflow.py  the command: simulate, compare, decide, write the study, re-simulate, report
report.py    reconcile.md and the measured-vs-predicted PNG
"""
