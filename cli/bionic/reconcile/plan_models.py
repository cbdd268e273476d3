"""The surviving wear mechanisms of a reconcile, fitted to its measured rows and predicting the menu.

Each mechanism predicts a row's mass loss as a function of its parameter theta and a factor f on
the study's wear coefficient K (the reconcile's scale): the reconcile effects (pressure power,
track engagement, third-body grit) through the same candidate models the reconcile fits
(candidates.simulate_candidates: the stored response curves, the grit runs), Archard as the base
model, and the run-in law (the pressure law with the caps wearing flat; its loss is not linear in K)
by its ODE on the runs' contact data at each (theta, f) (the reconcile's wear_run_in reads the
runs' stored level curves instead).  Every mechanism's (theta, ln f) is
fitted to the measured rows by weighted least squares and its covariance (Gauss-Newton, both rows'
uncertainties) is propagated to the menu's predictions.  Test durations other than the study's
need no run: the engine run does not depend on the duration, every law but the run-in scales
linearly with it, the run-in integrates its ODE to each weighing time.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd
from scipy import optimize
from scipy import stats as sps

from bionic.reconcile.candidates import Candidates
from bionic.study import Study
from bionic.units import SECONDS_PER_HOUR

if TYPE_CHECKING:  # pragma: no cover
    from bionic.metrics.mechanisms.contacts import RunContacts

#: the reconcile effects a plan compares, with the mechanism name the docs use
EFFECT_MECHANISMS: dict[str, str] = {
    "wear_pressure_power": "pressure_power",
    "wear_track_engagement": "track_engagement",
    "wear_third_body_grit": "third_body_grit",
}
RUN_IN = "pressure_power_run_in"
ARCHARD = "archard"

#: f(theta, ln f, which) -> predictions; `which` is "data" (the measured rows) or "menu"
Predict = Callable[[float, float, str], np.ndarray]


@dataclass(frozen=True)
class MenuRows:
    """The menu's observations: per observation its engine condition (index into the conditions'
    rows) and its weighing time."""

    condition: np.ndarray
    hours: np.ndarray
    study_hours: float

    @property
    def time_factor(self) -> np.ndarray:
        return self.hours / self.study_hours


@dataclass(frozen=True)
class Mechanism:
    """One candidate mechanism: its parameter and how it predicts the data and the menu."""

    name: str
    symbol: str
    unit: str
    bounds: tuple[float, float]  # (0, 0): no parameter
    start: float
    predict: Predict

    @property
    def has_parameter(self) -> bool:
        return self.bounds[1] > self.bounds[0]


@dataclass(frozen=True)
class MechanismFit:
    """A mechanism fitted to the measured rows: (theta, ln f), their covariance, chi^2 and p."""

    mechanism: Mechanism
    theta: float
    log_factor: float
    cov: np.ndarray  # 2x2 (theta, ln f); theta's row/column zero without a parameter
    chi2: float
    dof: int
    p_value: float
    at_bound: bool

    @property
    def theta_se(self) -> float:
        return math.sqrt(max(float(self.cov[0, 0]), 0.0))

    @property
    def factor(self) -> float:
        return math.exp(self.log_factor)

    @property
    def factor_se(self) -> float:
        return self.factor * math.sqrt(max(float(self.cov[1, 1]), 0.0))


def _effect_predict(cands_data: Candidates, cands_menu: Candidates, effect: str, menu: MenuRows) -> Predict:
    data_model = cands_data.models[effect].model
    menu_model = cands_menu.models[effect].model

    def predict(theta: float, log_f: float, which: str) -> np.ndarray:
        f = math.exp(log_f)
        if which == "data":
            return f * np.asarray(data_model(theta), float)
        raw = np.asarray(menu_model(theta), float)
        return f * raw[menu.condition] * menu.time_factor

    return predict


def _archard_predict(cands_data: Candidates, cands_menu: Candidates, menu: MenuRows) -> Predict:
    def predict(theta: float, log_f: float, which: str) -> np.ndarray:
        f = math.exp(log_f)
        if which == "data":
            return f * cands_data.base_raw
        return f * cands_menu.base_raw[menu.condition] * menu.time_factor

    return predict


def run_contacts(folder: Path) -> RunContacts:
    """The run-in law's inputs of a done sliding run (as its parse builds them)."""
    from bionic.engine.run import PARAMS
    from bionic.geometry.plate import PLATE_TRIANGLES_CSV
    from bionic.kinds.sliding import CONTACTS_ATOMS, CONTACTS_PAIR, CONTACTS_WALL, read_setup, read_sliding_metrics
    from bionic.metrics import mechanisms as mech
    from bionic.metrics import sliding as sm

    metrics = read_sliding_metrics(folder)
    setup = read_setup(folder)
    params = json.loads((folder / PARAMS).read_text(encoding="utf-8"))["params"]
    schedule = sm.Schedule.from_setup(setup)
    triangles = pd.read_csv(folder / PLATE_TRIANGLES_CSV)
    contacts = sm.read_contacts(
        folder,
        setup,
        triangles["body"].to_numpy(),
        {"atoms": CONTACTS_ATOMS, "pair": CONTACTS_PAIR, "wall": CONTACTS_WALL},
    )
    geometry = mech.ContactGeometry.from_run(setup, params, float(setup["stalk_contact_radius_m"]))
    return mech.RunContacts.build(contacts, schedule.contact_steps(), setup, geometry, float(metrics["steady_time_s"]))


def _run_in_predict(
    data_runs: Sequence[RunContacts], menu_runs: Sequence[RunContacts], data_hours: np.ndarray, menu: MenuRows
) -> Predict:
    """Mass loss with the caps wearing flat, integrated to each row's hours with K = f x the run's K."""
    from bionic.metrics.mechanisms.laws.pressure_power_run_in import mass_loss_mg

    cache: dict[tuple[int, int, float, float, float], float] = {}

    def one(which: int, index: int, run: RunContacts, m: float, f: float, hours: float) -> float:
        key = (which, index, round(m, 12), round(f, 12), hours)
        if key not in cache:
            timed = replace(run, duration_s=hours * SECONDS_PER_HOUR)
            cache[key] = mass_loss_mg(timed, m, f * timed.K)[0]
        return cache[key]

    def predict(theta: float, log_f: float, which: str) -> np.ndarray:
        m, f = min(max(theta, 0.0), 1.0), math.exp(log_f)
        if which == "data":
            return np.array([one(0, i, r, m, f, float(h)) for i, (r, h) in enumerate(zip(data_runs, data_hours))])
        return np.array([one(1, int(c), menu_runs[int(c)], m, f, float(h)) for c, h in zip(menu.condition, menu.hours)])

    return predict


def mechanisms(
    cands_data: Candidates,
    cands_menu: Candidates,
    menu: MenuRows,
    data_rows: Sequence[Study],
    *,
    run_in: bool = True,
) -> list[Mechanism]:
    """Archard, every reconcile wear effect both candidate sets hold, and the run-in law."""
    out = [Mechanism(ARCHARD, "-", "", (0.0, 0.0), 0.0, _archard_predict(cands_data, cands_menu, menu))]
    for effect, name in EFFECT_MECHANISMS.items():
        if effect in cands_data.models and effect in cands_menu.models:
            cm = cands_data.models[effect]
            lo, hi = cm.bounds
            out.append(
                Mechanism(
                    name,
                    cm.effect.symbol,
                    cm.effect.display_unit,
                    (lo, hi),
                    0.5 * (lo + hi),
                    _effect_predict(cands_data, cands_menu, effect, menu),
                )
            )
    if run_in:
        data_runs = [run_contacts(f) for f in cands_data.base_folders]
        menu_runs = [run_contacts(f) for f in cands_menu.base_folders]
        hours = np.array([float(r.wear.test_duration_h) for r in data_rows])
        out.append(Mechanism(RUN_IN, "m", "", (0.0, 1.0), 0.3, _run_in_predict(data_runs, menu_runs, hours, menu)))
    return out


def with_parameter_variance(cov: np.ndarray, extra: float) -> np.ndarray:
    """(theta, ln f) covariance with `extra` added to theta's variance as the fit would carry it:
    theta moved by an input the rows do not see, the scale refitted to the same rows, so ln f follows
    theta along the fit's own regression (slope cov[1,0] / cov[0,0]); ln f's variance given theta is
    unchanged and a measured row stays as well determined as the fit made it. A theta the fit fixed
    (variance 0) gets the extra variance alone."""
    slope = float(cov[1, 0] / cov[0, 0]) if cov[0, 0] > 0 else 0.0
    direction = np.array([1.0, slope])
    return cov + extra * np.outer(direction, direction)


def _jacobian(
    fun: Callable[[np.ndarray], np.ndarray], x: np.ndarray, bounds: tuple[float, float], free_theta: bool
) -> np.ndarray:
    """Central differences in (theta, ln f), one-sided at a bound of theta."""
    cols: list[np.ndarray] = []
    for k in (1, 0):
        if k == 0 and not free_theta:
            cols.insert(0, np.zeros_like(cols[0]))
            continue
        span = bounds[1] - bounds[0] if k == 0 else 1.0
        h = 1e-4 * span
        lo = x.copy()
        hi = x.copy()
        lo[k] -= h
        hi[k] += h
        if k == 0:
            lo[0] = max(lo[0], bounds[0])
            hi[0] = min(hi[0], bounds[1])
        cols.insert(0, (fun(hi) - fun(lo)) / (hi[k] - lo[k]))
    return np.column_stack(cols)


def _chi2(y: np.ndarray, u: np.ndarray, ref: np.ndarray, pred: np.ndarray, dpred: np.ndarray) -> float:
    """chi^2 with f calibrated on the reference rows, as the reconcile's Calibrator counts it: the
    other rows' residuals with the calibrated f's variance in their covariance (`dpred`: the
    predictions' derivative in ln f)."""
    info = float(np.sum((dpred[ref] / u[ref]) ** 2))
    chi2 = float(np.sum(((y[ref] - pred[ref]) / u[ref]) ** 2))
    test = ~ref
    if test.any():
        r = y[test] - pred[test]
        cov = np.diag(u[test] ** 2) + (np.outer(dpred[test], dpred[test]) / info if info > 0 else 0.0)
        chi2 += float(r @ np.linalg.solve(cov, r))
    return chi2 if math.isfinite(chi2) else math.inf


def fit(mech: Mechanism, y: np.ndarray, u: np.ndarray, reference: np.ndarray) -> MechanismFit:
    """(theta, ln f) by weighted least squares on the measured rows.  f is profiled on the
    reference rows (the smooth plate: every mechanism's loss there is linear in K, the run-in's
    too), as the reconcile's scale is; theta by a grid scan and a bounded Brent search."""
    y, u = np.asarray(y, float), np.asarray(u, float)
    ref = reference if reference.any() else np.ones(len(y), bool)

    def residual(x: np.ndarray) -> np.ndarray:
        return (y - mech.predict(float(x[0]), float(x[1]), "data")) / u

    def log_factor(theta: float) -> float:
        raw = mech.predict(theta, 0.0, "data")
        denom = float(np.sum(raw[ref] ** 2 / u[ref] ** 2))
        f = float(np.sum(y[ref] * raw[ref] / u[ref] ** 2)) / denom if denom > 0 else math.nan
        return math.log(f) if math.isfinite(f) and f > 0 else math.nan  # nan: no K reproduces the reference

    def cost(theta: float) -> float:
        lf = log_factor(theta)
        if not math.isfinite(lf):
            return math.inf
        r = residual(np.array([theta, lf]))
        value = float(r @ r)
        return value if math.isfinite(value) else math.inf

    if mech.has_parameter:
        lo, hi = mech.bounds
        grid = np.linspace(lo, hi, 11)
        costs = [cost(float(t)) for t in grid]
        best = int(np.argmin(costs))
        a, b = float(grid[max(best - 1, 0)]), float(grid[min(best + 1, len(grid) - 1)])
        res = optimize.minimize_scalar(cost, bounds=(a, b), method="bounded", options={"xatol": 1e-6 * (hi - lo)})
        theta = float(res.x) if float(res.fun) <= costs[best] else float(grid[best])
    else:
        theta = 0.0
    x = np.array([theta, log_factor(theta)])
    J = _jacobian(lambda z: mech.predict(float(z[0]), float(z[1]), "data") / u, x, mech.bounds, mech.has_parameter)
    chi2 = _chi2(y, u, ref, mech.predict(float(x[0]), float(x[1]), "data"), J[:, 1] * u)
    info = J.T @ J
    cov = np.linalg.pinv(info) if mech.has_parameter else np.diag([0.0, 1.0 / info[1, 1]])
    k = 2 if mech.has_parameter else 1
    dof = len(y) - k
    p = float(sps.chi2.sf(chi2, dof)) if dof > 0 else (1.0 if chi2 < 1e-6 else float(sps.chi2.sf(chi2, 1)))
    span = mech.bounds[1] - mech.bounds[0]
    at_bound = mech.has_parameter and min(x[0] - mech.bounds[0], mech.bounds[1] - x[0]) <= 1e-3 * span
    return MechanismFit(mech, float(x[0]), float(x[1]), cov, chi2, dof, p, bool(at_bound))


def menu_prediction(f: MechanismFit, same_run: np.ndarray, model_u_rel: float) -> tuple[np.ndarray, np.ndarray]:
    """Mean and covariance of the menu's predictions: the fit's covariance propagated (delta method)
    plus the model's relative scatter, common to the observations of one run (`same_run`)."""
    mech = f.mechanism
    x = np.array([f.theta, f.log_factor])
    mean = mech.predict(f.theta, f.log_factor, "menu")
    G = _jacobian(lambda z: mech.predict(float(z[0]), float(z[1]), "menu"), x, mech.bounds, mech.has_parameter)
    cov = G @ f.cov @ G.T + np.where(same_run, model_u_rel**2 * np.outer(mean, mean), 0.0)
    return mean, cov
