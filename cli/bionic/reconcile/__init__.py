"""Reconcile simulation with measurement (`bionic reconcile`).

problem.py   the value objects: Problem (observations, uncertainties, conditions, scales), Criteria, Verdict
measured.py  the measured-data CSV: schema, validation, replicates -> observations
responses.py the measured quantities, each predicting itself from a done run's metrics
effects.py   the effect library: named physical extensions of the model with a prior range and own limits
simulate.py  row studies, run points, response values of done runs (the model's predictions)
setup.py     the one set-up (rows, simulator, problem) of reconcile, the confusion matrix, synthetic data
candidates.py the candidates' signature runs and their models over theta
stats.py     residuals, significance, trend tests, candidate fits, BIC/AICc, LOO, LR/F tests,
             ambiguity and the decision of one step
scales.py    scale (nuisance) parameters the measurement calibrates (the wear coefficient K)
selection.py the one forward-selection loop (re-simulation callback), joint refits, the verdict
discrepancy.py  laws of what the library leaves (power / linear / two levels per condition)
confusion.py the measured confusion matrix (noisy replicates on cached runs)
truths.py    hidden truths that are not the simulator (analytic wear models) and the one score of an answer
workflow.py  the command: simulate, compare, decide, write the study, re-simulate, report
report.py    reconcile.md and the measured-vs-predicted PNG
"""
