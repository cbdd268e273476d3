"""Canonical analysis: the stationary point of a fitted surface and its kind."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import optimize as sopt

from bionic.doe import to_coded, to_natural
from bionic.errors import DesignError
from bionic.rsm.surface import FittedSurface
from bionic.rsm.terms import gradient_matrix, hessian_tensor, unit_term


@dataclass
class StationaryPoint:
    """Where the gradient vanishes; its kind from the eigenvalues of the second-order part."""

    x: dict[str, float]
    x_coded: dict[str, float]
    predicted: float
    kind: str  # minimum | maximum | saddle | ridge
    eigenvalues: tuple[float, ...]
    inside_region: bool

    def to_dict(self) -> dict[str, Any]:
        return {
            "x": self.x,
            "x_coded": self.x_coded,
            "predicted": self.predicted,
            "kind": self.kind,
            "eigenvalues": list(self.eigenvalues),
            "inside_region": self.inside_region,
        }


def second_order_part(surface: FittedSurface) -> tuple[np.ndarray, np.ndarray]:
    """(b, B): the coded first-order coefficients and the symmetric matrix of the second-order
    ones (b_ii on the diagonal, b_ij / 2 off it)."""
    k = len(surface.factors)
    params = dict(zip(surface.terms, np.asarray(surface.result.params)))
    b = np.array([params.get(unit_term(k, i), 0.0) for i in range(k)])
    B = np.zeros((k, k))
    for i in range(k):
        B[i, i] = params.get(unit_term(k, i, i), 0.0)
        for j in range(i + 1, k):
            B[i, j] = B[j, i] = params.get(unit_term(k, i, j), 0.0) / 2.0
    return b, B


def kind_of(eigenvalues: np.ndarray) -> str:
    """minimum (all > 0), maximum (all < 0), ridge (one ~ 0), saddle (mixed signs)."""
    scale = max(1.0, float(np.max(np.abs(eigenvalues))))
    if np.all(eigenvalues > 1e-9 * scale):
        return "minimum"
    if np.all(eigenvalues < -1e-9 * scale):
        return "maximum"
    if np.any(np.abs(eigenvalues) <= 1e-9 * scale):
        return "ridge"
    return "saddle"


def stationary_point(surface: FittedSurface) -> StationaryPoint:
    """Where the gradient vanishes, and its kind from the eigenvalues of the second-order part.

    For a quadratic model this is x_s = -B^-1 b / 2 with B the symmetric matrix of the coded
    second-order coefficients (b_ii on the diagonal, b_ij / 2 off it); its eigenvalues are
    Montgomery's canonical lambdas.  For a cubic model the gradient root nearest the
    quadratic-part estimate is found numerically and B is half the Hessian there.
    """
    if max(t.order for t in surface.terms) < 2:
        raise DesignError(f"model {surface.model}: a linear model has no stationary point")
    b, B = second_order_part(surface)
    eig = np.linalg.eigvalsh(B)
    if np.min(np.abs(eig)) <= 1e-12 * max(1.0, np.max(np.abs(eig))):
        raise DesignError(
            f"model {surface.model}: the second-order part is singular (a ridge): no unique stationary point"
        )
    xs = -0.5 * np.linalg.solve(B, b)
    if max(t.order for t in surface.terms) > 2:
        xs, eig = _cubic_root(surface, xs)
    clo = np.asarray(to_coded(surface.region_low, surface.low, surface.high))
    chi = np.asarray(to_coded(surface.region_high, surface.low, surface.high))
    inside = bool(np.all(xs >= clo - 1e-12) and np.all(xs <= chi + 1e-12))
    natural = np.atleast_1d(to_natural(xs, surface.low, surface.high))
    return StationaryPoint(
        {f: float(v) for f, v in zip(surface.factors, natural)},
        {f: float(v) for f, v in zip(surface.factors, xs)},
        float(surface.predict_coded(xs)[0]),
        kind_of(eig),
        tuple(float(e) for e in eig),
        inside,
    )


def _cubic_root(surface: FittedSurface, start: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The gradient root of a cubic surface nearest `start` and the eigenvalues of half its Hessian."""
    coef = np.asarray(surface.result.params)
    sol = sopt.root(
        lambda x: coef @ gradient_matrix(x, surface.terms),
        start,
        jac=lambda x: np.einsum("p,pij->ij", coef, hessian_tensor(x, surface.terms)),
    )
    if not sol.success:
        raise DesignError(f"model {surface.model}: no stationary point found near x = {start.round(3).tolist()}")
    B = 0.5 * np.einsum("p,pij->ij", coef, hessian_tensor(sol.x, surface.terms))
    return sol.x, np.linalg.eigvalsh(B)
