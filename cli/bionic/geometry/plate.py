"""The bottom plate: smooth, or a hexagonal array of hemispherical bumps (paper 2.1, 2.3).

Coordinates (SI, metres): the plate's top surface is z = 0, the plate spans
x in [-L/2, L/2] (its length, along the stalk axis) and y in [-W/2, W/2] (its width, the
sliding direction).  A bump of diameter D is the part above z = 0 of a sphere of diameter D
centred at z = -f (f = flattening, 0 for a hemisphere of height D/2): a spherical cap of height
D/2 - f and footprint radius sqrt((D/2)^2 - f^2).  That is exactly what a fixed sphere of
diameter D in the engine represents, so the two engine representations (fixed spheres, STL
mesh) describe the same surface.

Layout: a hexagonal (triangular) lattice of pitch p = D + S (S the edge-to-edge gap) or p = S
(``spacing_mode: pitch``), rows along the sliding direction (y, default) or along x, one bump
at the plate centre, every bump's footprint inside the plate (optionally only the bumps whose
footprint can reach the strip the stalk sweeps).

Meshes are built as triangle arrays (T, 3, 3) with a body index per triangle (0 = flat plate,
k >= 1 = bump k-1) and written as ASCII STL in millimetres (numpy-stl): the engine reads them
with ``scale 0.001``; CAD tools and ParaView open them as they are.
"""

from __future__ import annotations

import io
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Literal

import numpy as np

from bionic.errors import StudyError
from bionic.study.limits import LimitsSection, check_count
from bionic.study.sliding import PlateSection
from bionic.units import MM, UM

FLAT_BODY = 0
#: Names of the plate files in a run folder (fixed identifiers; documented in docs/sliding.md).
PLATE_STL = "plate.stl"
PLATE_TRIANGLES_CSV = "plate_triangles.csv"


@dataclass(frozen=True)
class Region:
    """An axis-aligned rectangle on the plate surface [m] (e.g. the strip the stalk sweeps)."""

    x_min: float
    x_max: float
    y_min: float
    y_max: float

    def contains(self, xy: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Mask of points (K, 2) within the rectangle grown by ``margin``."""
        return (
            (xy[:, 0] >= self.x_min - margin)
            & (xy[:, 0] <= self.x_max + margin)
            & (xy[:, 1] >= self.y_min - margin)
            & (xy[:, 1] <= self.y_max + margin)
        )


@dataclass(frozen=True)
class PlateGeometry:
    """The plate as numbers: outline, bump spheres, and what the layout was built from."""

    kind: Literal["smooth", "bumped"]
    length_m: float
    width_m: float
    thickness_m: float
    bump_diameter_m: float
    pitch_m: float
    flattening_m: float
    row_direction: Literal["x", "y"]
    centres_xy_m: np.ndarray = field(repr=False)  # (K, 2) bump centres on the surface
    region: Region | None = None
    tessellation: CapTessellation = field(default_factory=lambda: CapTessellation())

    @property
    def n_bumps(self) -> int:
        return int(len(self.centres_xy_m))

    @property
    def bump_radius_m(self) -> float:
        return self.bump_diameter_m / 2.0

    @property
    def bump_height_m(self) -> float:
        """Height of a bump above the plate surface: D/2 - f (0 for a smooth plate)."""
        return self.bump_radius_m - self.flattening_m if self.kind == "bumped" else 0.0

    @property
    def footprint_radius_m(self) -> float:
        """Radius of a bump's circular footprint on the plate surface."""
        r, f = self.bump_radius_m, self.flattening_m
        return math.sqrt(max(r * r - f * f, 0.0))

    @property
    def top_m(self) -> float:
        """Highest point of the plate surface (bump tops, or 0)."""
        return self.bump_height_m if self.n_bumps else 0.0

    def sphere_centres_m(self) -> np.ndarray:
        """(K, 3) centres of the fixed spheres that represent the bumps (z = -f)."""
        z = np.full((self.n_bumps, 1), -self.flattening_m)
        return np.hstack([self.centres_xy_m, z])

    def bump_volume_m3(self) -> float:
        """Volume of one spherical cap of height h = D/2 - f: pi h^2 (3R - h) / 3."""
        r, h = self.bump_radius_m, self.bump_height_m
        return math.pi * h * h * (3 * r - h) / 3.0

    def describe(self) -> dict[str, float | int | str]:
        """Headline numbers of the layout (for metrics.json and reports)."""
        return {
            "plate_kind": self.kind,
            "n_bumps": self.n_bumps,
            "bump_diameter_m": self.bump_diameter_m,
            "bump_height_m": self.bump_height_m,
            "bump_pitch_m": self.pitch_m,
            "bump_gap_m": self.pitch_m - 2 * self.footprint_radius_m if self.n_bumps else 0.0,
            "plate_length_m": self.length_m,
            "plate_width_m": self.width_m,
        }


@dataclass(frozen=True)
class CapTessellation:
    """How a bump cap is triangulated (every vertex on the bump's sphere, so every facet lies
    inside it by its chordal error).

    ``chord_tolerance_m == 0``: uniform latitude rings (``segments`` around, ``segments / 4``
    rings, the apex a vertex shared by a fan of ``segments`` triangles).  ``> 0``: graded rings:
    up to the polar angle ``fine_angle_rad`` (from the apex, where the stalk touches) every
    facet's chordal error - the largest distance between the facet and the sphere - stays
    within the tolerance (near-equilateral triangles, a hexagon around the apex, the number of
    vertices per ring growing with the polar angle); below it the triangles grow by
    ``growth`` x their size per unit arc length up to the base ring of ``segments`` vertices.
    """

    chord_tolerance_m: float = 0.0
    fine_angle_rad: float = math.radians(40.0)
    growth: float = 0.5

    def __post_init__(self) -> None:
        if not (self.chord_tolerance_m >= 0 and math.isfinite(self.chord_tolerance_m)):
            raise StudyError(f"plate.mesh_chord_tolerance_um = {self.chord_tolerance_m / UM}: must be >= 0")
        if not 0 < self.fine_angle_rad <= math.pi / 2:
            raise StudyError(f"plate.mesh_fine_angle_deg = {math.degrees(self.fine_angle_rad)}: must be in (0, 90]")

    @classmethod
    def of(cls, plate: PlateSection) -> CapTessellation:
        """The tessellation a study's plate section asks for."""
        return cls(plate.mesh_chord_tolerance_um * UM, math.radians(plate.mesh_fine_angle_deg))


def bump_pitch_m(plate: PlateSection) -> float:
    """Centre-to-centre distance of neighbouring bumps: D + S (gap) or S (pitch mode)."""
    d, s = plate.bump_diameter_mm * MM, plate.bump_spacing_mm * MM
    return d + s if plate.spacing_mode == "gap" else s


def hex_centres(
    length_m: float,
    width_m: float,
    pitch_m: float,
    footprint_radius_m: float,
    row_direction: Literal["x", "y"] = "y",
    region: Region | None = None,
    reach_m: float = 0.0,
    edge_margin_m: float = 0.0,
) -> np.ndarray:
    """Centres (K, 2) of a hexagonal lattice with one site at the origin, rows along
    ``row_direction`` (spacing ``pitch`` within a row, rows ``pitch * sqrt(3)/2`` apart, every
    other row shifted by half a pitch); kept when the footprint lies inside the plate at least
    ``edge_margin_m`` from its edge and, with a region, when the centre lies within ``reach_m``
    of it.  Sorted by (row, position)."""
    if pitch_m <= 0:
        raise StudyError(f"plate pitch = {pitch_m} m: must be positive")
    along, across = (width_m, length_m) if row_direction == "y" else (length_m, width_m)
    row_gap = pitch_m * math.sqrt(3.0) / 2.0
    n_rows = int(math.floor(across / 2.0 / row_gap)) + 1
    n_along = int(math.floor(along / 2.0 / pitch_m)) + 2
    points = []
    for j in range(-n_rows, n_rows + 1):
        shift = 0.5 * pitch_m if j % 2 else 0.0
        for i in range(-n_along, n_along + 1):
            points.append((i * pitch_m + shift, j * row_gap))
    xy = np.array(points, dtype=float)
    if row_direction == "y":
        xy = xy[:, ::-1]  # (along, across) -> (x = across, y = along)
    eps = 1e-12
    reach = footprint_radius_m + edge_margin_m
    inside = (np.abs(xy[:, 0]) + reach <= length_m / 2 + eps) & (np.abs(xy[:, 1]) + reach <= width_m / 2 + eps)
    if region is not None:
        inside &= region.contains(xy, margin=reach_m)
    xy = xy[inside]
    order = np.lexsort((xy[:, 1], xy[:, 0])) if row_direction == "y" else np.lexsort((xy[:, 0], xy[:, 1]))
    return xy[order]


def plate_geometry(
    plate: PlateSection,
    kind: Literal["smooth", "bumped"] | None = None,
    swept: Region | None = None,
    reach_m: float = 0.0,
) -> PlateGeometry:
    """The plate of a study section.  With ``plate.bumps_in == "swept"`` and a swept region,
    only bumps whose centre lies within ``reach_m`` of that region are kept (bumps the stalk
    can never touch change nothing but the cost of a mesh)."""
    chosen = kind or plate.kind
    length, width = plate.length_mm * MM, plate.width_mm * MM
    d, f = plate.bump_diameter_mm * MM, plate.bump_flattening_mm * MM
    pitch = bump_pitch_m(plate)
    region = swept if plate.bumps_in == "swept" else None
    if chosen == "smooth":
        centres = np.zeros((0, 2))
    else:
        footprint = math.sqrt(max((d / 2) ** 2 - f * f, 0.0))
        centres = hex_centres(
            length, width, pitch, footprint, plate.row_direction, region, reach_m, plate.edge_margin_mm * MM
        )
        if len(centres) == 0:
            raise StudyError(
                f"plate.bump_diameter_mm = {plate.bump_diameter_mm}: no bump fits on the "
                f"{plate.length_mm} x {plate.width_mm} mm plate"
                + (" within the swept strip" if region is not None else "")
            )
    return PlateGeometry(
        chosen,
        length,
        width,
        plate.thickness_mm * MM,
        d,
        pitch,
        f,
        plate.row_direction,
        centres,
        region,
        CapTessellation.of(plate),
    )


# --------------------------------------------------------------------------------------------
# triangulation
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PlateMesh:
    """Triangles (T, 3, 3) [m], counter-clockwise seen from outside, with a body per triangle
    (0 flat plate, k >= 1 bump k-1) and the boundary outline of the top surface."""

    triangles_m: np.ndarray
    body: np.ndarray
    closed: bool

    @property
    def n_triangles(self) -> int:
        return int(len(self.triangles_m))

    def areas_m2(self) -> np.ndarray:
        t = self.triangles_m
        return 0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1)

    def centroids_m(self) -> np.ndarray:
        return self.triangles_m.mean(axis=1)


def rings_for(segments: int) -> int:
    """Latitude rings of a bump cap for ``segments`` around it (quarter circle ~ segments/4)."""
    return max(2, int(round(segments / 4)))


def _cap(
    centre: np.ndarray,
    radius: float,
    flattening: float,
    segments: int,
    phase: float,
    tessellation: CapTessellation | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Triangles of one spherical cap above z = 0 (every vertex on the sphere) and its base ring
    (segments, 3) at z = 0: uniform rings, or graded rings with a chordal tolerance."""
    if tessellation is not None and tessellation.chord_tolerance_m > 0:
        thetas, counts = cap_rings(radius, flattening, segments, tessellation)
        return _graded_cap(centre, radius, flattening, thetas, counts)
    rings = rings_for(segments)
    theta_max = math.acos(min(1.0, flattening / radius)) if radius > 0 else 0.0
    phis = phase + 2 * math.pi * np.arange(segments) / segments
    top = np.array([centre[0], centre[1], radius - flattening])
    levels = []
    for k in range(1, rings + 1):
        theta = theta_max * k / rings
        rho = radius * math.sin(theta)
        z = radius * math.cos(theta) - flattening if k < rings else 0.0
        ring = np.column_stack([centre[0] + rho * np.cos(phis), centre[1] + rho * np.sin(phis), np.full(segments, z)])
        levels.append(ring)
    tris = []
    first = levels[0]
    for j in range(segments):
        tris.append((top, first[j], first[(j + 1) % segments]))
    for upper, lower in zip(levels[:-1], levels[1:]):
        for j in range(segments):
            jn = (j + 1) % segments
            tris.append((upper[j], lower[j], lower[jn]))
            tris.append((upper[j], lower[jn], upper[jn]))
    return np.array(tris, dtype=float), levels[-1]


#: refuse tessellations finer than this many triangles per bump (the engine's cost per step grows
#: with the triangle count, docs/sliding.md "Cost")
MAX_CAP_TRIANGLES = 20000
#: target edge = SAFETY x the equilateral edge whose chordal error is the tolerance (the rings'
#: mismatched vertex counts make some triangles less regular; checked by `chordal_errors_m`)
_EDGE_SAFETY = 0.9


def cap_rings(
    radius: float, flattening: float, segments: int, tessellation: CapTessellation
) -> tuple[np.ndarray, np.ndarray]:
    """Polar angles (from the apex) and vertex counts of the graded rings of a cap, apex
    excluded; the last ring is the footprint (polar angle acos(f / R), ``segments`` vertices).

    Target edge length L(theta): in the fine zone the edge of an equilateral triangle whose
    chordal error is the tolerance, L_f = sqrt(3) sqrt(2 R tol - tol^2) (x a safety factor);
    beyond it L grows by ``growth`` per unit arc length up to the footprint's chord
    L_c = 2 r_foot sin(pi / segments).  Ring spacing sqrt(3)/2 L / R (equilateral rows), placed
    by equidistributing the integral of 1 / spacing so the last ring falls on the footprint;
    vertices per ring ceil(2 pi R sin(theta) / L), at least 6; the footprint ring has ``segments``
    vertices, or more when the fine zone reaches it (the flat part is triangulated against it)."""
    r, tol = radius, tessellation.chord_tolerance_m
    theta_max = math.acos(min(1.0, flattening / r))
    r_foot = r * math.sin(theta_max)
    coarse = 2 * r_foot * math.sin(math.pi / segments)
    fine = _EDGE_SAFETY * math.sqrt(3.0) * math.sqrt(max(2 * r * tol - tol * tol, 0.0))
    fine = min(fine, coarse)

    def edge(theta: np.ndarray) -> np.ndarray:
        return np.minimum(coarse, fine + tessellation.growth * r * np.maximum(theta - tessellation.fine_angle_rad, 0.0))

    grid = np.linspace(0.0, theta_max, 4097)
    density = 1.0 / (0.5 * math.sqrt(3.0) * edge(grid) / r)  # rings per radian
    cumulative = np.concatenate([[0.0], np.cumsum(0.5 * (density[1:] + density[:-1]) * np.diff(grid))])
    n_rings = max(2, int(math.ceil(cumulative[-1] - 1e-9)))
    thetas = np.interp(np.arange(1, n_rings + 1) * cumulative[-1] / n_rings, cumulative, grid)
    thetas[-1] = theta_max
    # the spacing actually used is at most the target; the edge follows the spacing
    counts = np.maximum(6, np.ceil(2 * math.pi * r * np.sin(thetas) / edge(thetas) - 1e-9)).astype(int)
    # in the fine zone 6k vertices on ring k: the rows of a hexagonal (geodesic) lattice, whose
    # triangles stay near-equilateral (rings with other count steps make near-square quads)
    fine_rings = thetas <= tessellation.fine_angle_rad + 1e-12
    hexagonal = 6 * np.arange(1, len(thetas) + 1)
    counts = np.where(fine_rings, np.maximum(counts, hexagonal), counts)
    # the footprint ring: ``segments`` vertices, more where the fine zone reaches the footprint
    foot_edge = edge(np.array([theta_max]))[0]
    counts[-1] = max(segments, int(math.ceil(math.pi / math.asin(min(1.0, foot_edge / (2 * r_foot))) - 1e-9)))
    n_triangles = int(counts[0] + np.sum(counts[:-1] + counts[1:]))
    if n_triangles > MAX_CAP_TRIANGLES:
        raise StudyError(
            f"plate.mesh_chord_tolerance_um = {tol / UM:g}: {n_triangles} triangles per bump (at most "
            f"{MAX_CAP_TRIANGLES}); use a larger tolerance or a smaller plate.mesh_fine_angle_deg "
            f"({math.degrees(tessellation.fine_angle_rad):g})"
        )
    return thetas, counts


@lru_cache(maxsize=32)
def _origin_cap(
    radius: float, flattening: float, segments: int, tessellation: CapTessellation
) -> tuple[np.ndarray, np.ndarray]:
    """`_cap` at the origin, built once per cap shape (plates of one bump size share it; the
    graded cap is the costliest part of a plate mesh).  Read-only arrays: callers translate copies."""
    cap, ring = _cap(np.zeros(2), radius, flattening, segments, phase=0.0, tessellation=tessellation)
    cap.setflags(write=False)
    ring.setflags(write=False)
    return cap, ring


def _circumradius(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> float:
    """Circumradius of the triangle abc (sets a facet's chordal error: ~rho^2 / 2R)."""
    ab, bc, ca = np.linalg.norm(b - a), np.linalg.norm(c - b), np.linalg.norm(a - c)
    area2 = np.linalg.norm(np.cross(b - a, c - a))
    return math.inf if area2 <= 0 else ab * bc * ca / (2.0 * area2)


def _band(upper: np.ndarray, lower: np.ndarray) -> list:
    """Triangles between two closed rings of vertices (both counter-clockwise in phi, starting
    near phi = 0; outward normals): walk both rings at once, each step closing whichever of the
    two candidate triangles has the smaller circumradius (so the smaller chordal error), which
    keeps the triangles near-equilateral where the vertex counts differ."""
    nu, nl = len(upper), len(lower)
    tris = []
    i = j = 0
    while i < nu or j < nl:
        if i < nu and j < nl:
            advance_upper = _circumradius(upper[i], lower[j], upper[(i + 1) % nu]) < _circumradius(
                upper[i], lower[j], lower[(j + 1) % nl]
            )
        else:
            advance_upper = i < nu
        if advance_upper:
            tris.append((upper[i], lower[j % nl], upper[(i + 1) % nu]))
            i += 1
        else:
            tris.append((upper[i % nu], lower[j], lower[(j + 1) % nl]))
            j += 1
    return tris


def _cap_rings(
    radius: float,
    flattening: float,
    thetas: np.ndarray,
    counts: np.ndarray,
    centre_xy: tuple[float, float] | None = None,
    first_z: float | None = None,
) -> list[np.ndarray]:
    """A cap's vertex rings from the pole down (ring k at polar angle thetas[k], counts[k]
    vertices): every other ring turned by half its vertex spacing (rows of near-equilateral
    triangles), the last (footprint) ring at phi = 0 and z = 0; `first_z` puts the first ring at
    that height exactly (a worn cap's plateau edge), `centre_xy` shifts the rings in x, y."""
    rings = []
    n_rings = len(thetas)
    for k, (theta, n) in enumerate(zip(thetas, counts)):
        last = k == n_rings - 1
        phase = 0.0 if last or (n_rings - 1 - k) % 2 == 0 else math.pi / n
        phi = phase + 2 * math.pi * np.arange(n) / n
        rho = radius * math.sin(theta)
        if last:
            z = 0.0
        elif k == 0 and first_z is not None:
            z = first_z
        else:
            z = radius * math.cos(theta) - flattening
        x, y = rho * np.cos(phi), rho * np.sin(phi)
        if centre_xy is not None:
            x, y = centre_xy[0] + x, centre_xy[1] + y
        rings.append(np.column_stack([x, y, np.full(n, z)]))
    return rings


def _graded_cap(
    centre: np.ndarray, radius: float, flattening: float, thetas: np.ndarray, counts: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The cap from its rings: apex fan, then bands between consecutive rings.  Ring k is turned
    by half its vertex spacing on every other ring (rows of near-equilateral triangles); the
    footprint ring starts at phi = 0 like the uniform one."""
    top = np.array([centre[0], centre[1], radius - flattening])
    rings = _cap_rings(radius, flattening, thetas, counts, centre_xy=(centre[0], centre[1]))
    first, n0 = rings[0], len(rings[0])
    tris = [(top, first[j], first[(j + 1) % n0]) for j in range(n0)]
    for upper, lower in zip(rings, rings[1:]):
        tris += _band(upper, lower)
    return np.array(tris, dtype=float), rings[-1]


def _worn_rings(
    radius: float, flattening: float, height_left_m: float, segments: int, tessellation: CapTessellation | None
) -> tuple[np.ndarray, np.ndarray]:
    """Polar angles and vertex counts of a worn cap's rings: the unworn cap's rings below the
    plateau's edge (polar angle acos((h + f) / R)), with the edge itself as the first ring (the
    unworn ring nearest it dropped when closer than 0.4 of the next ring spacing, so no sliver band).
    The footprint ring is the unworn one (same vertex count: the flat part meets it unchanged)."""
    if tessellation is not None and tessellation.chord_tolerance_m > 0:
        thetas, counts = cap_rings(radius, flattening, segments, tessellation)
    else:
        rings = rings_for(segments)
        theta_max = math.acos(min(1.0, flattening / radius))
        thetas = theta_max * np.arange(1, rings + 1) / rings
        counts = np.full(rings, segments)
    theta_p = math.acos(min(1.0, (height_left_m + flattening) / radius))
    below = np.flatnonzero(thetas > theta_p + 1e-12)
    below = below[below < len(thetas) - 1]  # the footprint ring is always kept (appended below)
    if len(below) and len(below) + 1 < len(thetas):
        gap = thetas[below[0]] - theta_p
        next_gap = (thetas[below[1]] if len(below) > 1 else thetas[-1]) - thetas[below[0]]
        if gap < 0.4 * next_gap:
            below = below[1:]
    edge_count = int(counts[below[0]]) if len(below) else int(counts[-1])
    kept_t = np.concatenate([[theta_p], thetas[below], [thetas[-1]]])
    kept_n = np.concatenate([[max(6, edge_count)], counts[below], [counts[-1]]]).astype(int)
    return kept_t, kept_n


def _flat_polygon(ring: np.ndarray) -> list:
    """Triangles of a convex planar polygon (its vertices counter-clockwise) with no interior
    vertex: a zigzag strip between the two ends of the ring.  Why not a fan from the centre: the
    engine counts a sphere centred exactly above a vertex shared by coplanar triangles twice for
    some fans (measured: 6, 18, 20 triangles double the force, 5, 7, 21, 24 do not; 0.1 um off the
    vertex every fan is right), and a stalk sphere sliding over a bump's axis passes there."""
    n = len(ring)
    tris = []
    lo, hi = 0, n - 1
    while hi - lo >= 2:
        tris.append((ring[lo], ring[lo + 1], ring[hi]))
        lo += 1
        if hi - lo >= 2:
            tris.append((ring[lo], ring[hi - 1], ring[hi]))
            hi -= 1
    return tris


def worn_cap(
    radius: float,
    flattening: float,
    height_left_m: float,
    segments: int,
    tessellation: CapTessellation | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Triangles of a bump cap worn flat at ``height_left_m`` above the plate, at the origin, and
    its footprint ring (the unworn cap's): a flat plateau (coplanar triangles at z = h spanning
    the edge ring, `_flat_polygon`, so a stalk sphere on it has the engine's exact sphere-on-plane
    Hertz contact) and the unworn cap's spherical rim below it.  h >= R - f is the unworn cap
    (`_origin_cap`, byte for byte); h <= 0 a bump worn away (a flat disc in the footprint)."""
    full = radius - flattening
    if height_left_m >= full:
        return _origin_cap(radius, flattening, segments, tessellation or CapTessellation())
    h = max(float(height_left_m), 0.0)
    thetas, counts = _worn_rings(radius, flattening, h, segments, tessellation)
    if h <= 0.0:
        thetas, counts = thetas[-1:], counts[-1:]
    rings = _cap_rings(radius, flattening, thetas, counts, first_z=h)
    tris = _flat_polygon(rings[0])
    for upper, lower in zip(rings, rings[1:]):
        tris += _band(upper, lower)
    return np.array(tris, dtype=float), rings[-1]


def chordal_errors_m(triangles_m: np.ndarray, centre_m: np.ndarray, radius_m: float) -> np.ndarray:
    """Per triangle, the largest depth of the facet inside the sphere (centre, radius): R minus
    the distance from the centre to the nearest point of the triangle (0 for a triangle whose
    vertices lie on the sphere and which is a point; negative where a facet lies outside)."""
    t = np.asarray(triangles_m, dtype=float)
    p = np.asarray(centre_m, dtype=float)[None, :]
    a, b, c = t[:, 0], t[:, 1], t[:, 2]
    n = np.cross(b - a, c - a)
    n /= np.linalg.norm(n, axis=1)[:, None]
    d = np.einsum("ij,ij->i", p - a, n)
    q = p - d[:, None] * n  # projection of the centre onto each facet's plane
    inside = np.ones(len(t), dtype=bool)
    for u, v in ((a, b), (b, c), (c, a)):
        inside &= np.einsum("ij,ij->i", np.cross(v - u, q - u), n) >= 0

    def segment_distance(u: np.ndarray, v: np.ndarray) -> np.ndarray:
        e = v - u
        s = np.clip(np.einsum("ij,ij->i", p - u, e) / np.einsum("ij,ij->i", e, e), 0.0, 1.0)
        return np.linalg.norm(p - (u + s[:, None] * e), axis=1)

    edges = np.minimum(np.minimum(segment_distance(a, b), segment_distance(b, c)), segment_distance(c, a))
    nearest = np.where(inside, np.abs(d), edges)
    return radius_m - nearest


def _outline(length: float, width: float, spacing: float) -> np.ndarray:
    """Boundary points of the plate rectangle, counter-clockwise from (-L/2, -W/2)."""

    def edge(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        n = 1 if math.isinf(spacing) else max(1, int(math.ceil(np.linalg.norm(b - a) / spacing)))
        t = np.arange(n) / n
        return a[None, :] + t[:, None] * (b - a)[None, :]

    c = np.array(
        [[-length / 2, -width / 2], [length / 2, -width / 2], [length / 2, width / 2], [-length / 2, width / 2]]
    )
    return np.vstack([edge(c[i], c[(i + 1) % 4]) for i in range(4)])


def plate_mesh(
    geom: PlateGeometry,
    segments: int = 16,
    flat_cell_m: float = 0.0,
    solid: bool = False,
    max_triangles: int | None = None,
    heights_left_m: Sequence[float] | np.ndarray | None = None,
) -> PlateMesh:
    """Triangulate the plate's top surface (flat part + bump caps); with ``solid`` add the sides
    and the bottom (thickness) so the mesh is closed (watertight) for CAD.  ``heights_left_m``
    (one per bump, `geometry.worn.PlateState`) gives worn bumps a flat-topped cap (`worn_cap`);
    a bump at its full height keeps the unworn cap, so an unworn state gives the same mesh.

    The flat part is a Delaunay triangulation of the outline, the bumps' footprint rings and
    optional fill points every ``flat_cell_m`` away from the bumps; triangles inside a footprint
    are dropped and every footprint edge is checked to be present (else the surface would have
    a crack), which fails only for nearly touching bumps with a coarse tessellation.
    The triangle count is checked against ``max_triangles`` (default: engine.limits'
    default) once one cap is triangulated, before the caps and the flat part are built.
    """
    if segments < 6:
        raise StudyError(f"plate.mesh_segments = {segments}: must be at least 6")
    r_foot = geom.footprint_radius_m
    if flat_cell_m > 0:
        spacing = flat_cell_m
    elif geom.n_bumps:
        spacing = max(geom.pitch_m, 0.25 * min(geom.length_m, geom.width_m))
    else:
        spacing = math.inf  # a smooth plate without fill points: its four corners, two triangles
    outline = _outline(geom.length_m, geom.width_m, spacing)
    caps, rings = [], []
    n_ring = segments
    if geom.n_bumps:  # every bump has the same cap: triangulate it once, then translate it
        cap, ring = _origin_cap(geom.bump_radius_m, geom.flattening_m, segments, geom.tessellation)
        n_ring = len(ring)
        _check_triangles(geom, len(cap), n_ring, len(outline), flat_cell_m, max_triangles)
        if heights_left_m is not None and len(heights_left_m) != geom.n_bumps:
            raise StudyError(f"plate state: {len(heights_left_m)} bump heights for a plate of {geom.n_bumps} bumps")
        for k, (cx, cy) in enumerate(geom.centres_xy_m):
            own = cap
            if heights_left_m is not None and heights_left_m[k] < geom.bump_height_m:
                own, _ = worn_cap(
                    geom.bump_radius_m, geom.flattening_m, float(heights_left_m[k]), segments, geom.tessellation
                )
            caps.append(own + np.array([cx, cy, 0.0]))
            rings.append(ring[:, :2] + np.array([cx, cy]))
    points = [outline] + rings
    if flat_cell_m > 0:
        nx = int(math.floor(geom.length_m / flat_cell_m))
        ny = int(math.floor(geom.width_m / flat_cell_m))
        gx = (np.arange(1, nx) - nx / 2) * flat_cell_m if nx > 1 else np.zeros(0)
        gy = (np.arange(1, ny) - ny / 2) * flat_cell_m if ny > 1 else np.zeros(0)
        grid = np.column_stack([np.repeat(gx, len(gy)), np.tile(gy, len(gx))]).reshape(-1, 2)
        if len(grid) and geom.n_bumps:
            dist = np.min(np.linalg.norm(grid[:, None, :] - geom.centres_xy_m[None, :, :], axis=2), axis=1)
            grid = grid[dist > r_foot + 0.5 * flat_cell_m]
        points.append(grid)
    pts = np.vstack(points)
    from scipy.spatial import Delaunay  # here, not at import (a rerun that builds no plate never pays for it)

    tri = Delaunay(pts, qhull_options="Qbb Qc Qz Q12")
    simplices = tri.simplices
    centroids = pts[simplices].mean(axis=1)
    if geom.n_bumps:
        dist = np.min(np.linalg.norm(centroids[:, None, :] - geom.centres_xy_m[None, :, :], axis=2), axis=1)
        simplices = simplices[dist > r_foot * math.cos(math.pi / n_ring) * 0.999]
        _check_rings(simplices, len(outline), len(geom.centres_xy_m), n_ring)
    flat = pts[simplices]
    # orient counter-clockwise seen from +z
    cross = (flat[:, 1, 0] - flat[:, 0, 0]) * (flat[:, 2, 1] - flat[:, 0, 1]) - (flat[:, 1, 1] - flat[:, 0, 1]) * (
        flat[:, 2, 0] - flat[:, 0, 0]
    )
    flat = np.where((cross < 0)[:, None, None], flat[:, [0, 2, 1]], flat)
    flat3 = np.concatenate([flat, np.zeros(flat.shape[:2] + (1,))], axis=2)
    parts = [flat3] + caps
    bodies = [np.full(len(flat3), FLAT_BODY)] + [np.full(len(c), k + 1) for k, c in enumerate(caps)]
    if solid:
        sides, bottom = _sides_and_bottom(outline, geom.thickness_m)
        parts += [sides, bottom]
        bodies += [np.full(len(sides), -1), np.full(len(bottom), -1)]
    return PlateMesh(np.concatenate(parts), np.concatenate(bodies).astype(int), closed=solid)


def _check_triangles(
    geom: PlateGeometry, per_cap: int, n_ring: int, n_outline: int, flat_cell_m: float, max_triangles: int | None
) -> None:
    """Refuse a mesh whose caps + flat fill would exceed the triangle limit (before building)."""
    fill = (geom.length_m / flat_cell_m) * (geom.width_m / flat_cell_m) if flat_cell_m > 0 else 0.0
    # Delaunay of N points has < 2 N triangles; the caps add per_cap each
    count = geom.n_bumps * per_cap + 2 * (fill + n_outline + geom.n_bumps * n_ring)
    limit = max_triangles if max_triangles is not None else LimitsSection().max_triangles
    check_count(
        "mesh triangles",
        count,
        limit,
        "engine.limits.max_triangles",
        f"{geom.n_bumps} bumps of {per_cap} triangles (plate.mesh_chord_tolerance_um, "
        f"plate.mesh_segments) and the flat part",
    )


def _check_rings(simplices: np.ndarray, offset: int, n_bumps: int, segments: int) -> None:
    """Every footprint edge of every bump must be an edge of the flat triangulation."""
    tri = np.asarray(simplices, dtype=np.int64).reshape(-1, 3)
    pairs = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    size = int(tri.max(initial=0)) + 1 if len(tri) else 1
    size = max(size, offset + n_bumps * segments)
    edges = np.min(pairs, axis=1) * size + np.max(pairs, axis=1)
    base = offset + segments * np.arange(n_bumps, dtype=np.int64)[:, None]
    j = np.arange(segments, dtype=np.int64)[None, :]
    u, v = base + j, base + (j + 1) % segments
    wanted = np.minimum(u, v) * size + np.maximum(u, v)
    missing = ~np.isin(wanted, edges)
    if missing.any():
        k, edge = (int(i) for i in np.argwhere(missing)[0])
        raise StudyError(
            f"plate.bump_spacing_mm: bumps are too close for a watertight mesh with "
            f"mesh_segments = {segments} (bump {k} footprint edge {edge} missing); use "
            f"representation 'spheres', a larger spacing or more segments"
        )


def _sides_and_bottom(outline: np.ndarray, thickness: float) -> tuple[np.ndarray, np.ndarray]:
    """Side quads from the top outline (z = 0) to z = -t and a fan bottom, outward normals."""
    n = len(outline)
    top = np.column_stack([outline, np.zeros(n)])
    low = np.column_stack([outline, np.full(n, -thickness)])
    sides = []
    for i in range(n):
        j = (i + 1) % n
        sides.append((top[i], low[i], low[j]))
        sides.append((top[i], low[j], top[j]))
    centre = np.array([0.0, 0.0, -thickness])
    bottom = [(centre, low[(i + 1) % n], low[i]) for i in range(n)]
    return np.array(sides), np.array(bottom)


# --------------------------------------------------------------------------------------------
# files
# --------------------------------------------------------------------------------------------


def stl_bytes(mesh: PlateMesh, name: str = "bionic_plate", binary: bool = False) -> bytes:
    """The mesh as an STL in millimetres (ASCII for the engine, binary for a compact CAD file)."""
    from stl import Mode
    from stl import mesh as stl_mesh

    data = np.zeros(mesh.n_triangles, dtype=stl_mesh.Mesh.dtype)
    solid = stl_mesh.Mesh(data, remove_empty_areas=False)
    solid.vectors[:] = mesh.triangles_m / MM
    solid.update_normals()
    if not binary:
        return _ascii_stl(name, solid.normals, solid.vectors)
    buffer = io.BytesIO()
    solid.save(name, fh=buffer, mode=Mode.BINARY, update_normals=False)
    # numpy-stl's 80-byte header holds the wall-clock time: fix it, or every run hash differs
    return f"bionic {name}".encode("ascii", "replace")[:80].ljust(80, b" ") + buffer.getvalue()[80:]


#: one facet of an ASCII STL as numpy-stl writes it (9 significant digits: float32 round-trips)
_FACET = (
    "facet normal %.9g %.9g %.9g\n  outer loop\n"
    "    vertex %.9g %.9g %.9g\n    vertex %.9g %.9g %.9g\n    vertex %.9g %.9g %.9g\n"
    "  endloop\nendfacet\n"
)


def _ascii_stl(name: str, normals: np.ndarray, vectors: np.ndarray) -> bytes:
    """The bytes numpy-stl's ASCII writer produces for these float32 normals and vertices, built in
    one pass (its pure-Python writer, ~0.2 s per 10 000 triangles, was most of a mesh plate's set-up)."""
    rows = np.concatenate([normals.reshape(-1, 3), vectors.reshape(-1, 9)], axis=1).tolist()  # exact floats
    label = name.encode("ascii", "replace")
    body = "".join([_FACET % tuple(row) for row in rows]).encode("ascii")
    return b"solid " + label + b"\n" + body + b"endsolid " + label + b"\n"


def triangle_table(mesh: PlateMesh):  # -> pandas.DataFrame
    """One row per triangle in STL order: id, body (0 flat, k bump k-1), centroid [m], area [m^2]."""
    import pandas as pd

    c = mesh.centroids_m()
    return pd.DataFrame(
        {
            "triangle": np.arange(mesh.n_triangles),
            "body": mesh.body,
            "x_m": c[:, 0],
            "y_m": c[:, 1],
            "z_m": c[:, 2],
            "area_m2": mesh.areas_m2(),
        }
    )


#: header of the triangle table's CSV text (`triangle_csv`)
TRIANGLE_COLUMNS = ("triangle", "body", "x_m", "y_m", "z_m", "area_m2")


def triangle_csv(mesh: PlateMesh) -> str:
    """`triangle_table(mesh)` as CSV text, the bytes of ``to_csv(index=False, float_format="%.9g")``
    written without pandas (~50x faster: the table is part of every sliding run's identity)."""
    c = mesh.centroids_m()
    rows = zip(
        range(mesh.n_triangles),
        mesh.body.tolist(),
        c[:, 0].tolist(),
        c[:, 1].tolist(),
        c[:, 2].tolist(),
        mesh.areas_m2().tolist(),
    )
    lines = [",".join(TRIANGLE_COLUMNS)] + ["%d,%d,%.9g,%.9g,%.9g,%.9g" % row for row in rows]  # noqa: UP031 - as pandas
    return "\n".join(lines) + "\n"


def edge_use_counts(mesh: PlateMesh, decimals: int = 12) -> dict[tuple, int]:
    """How many triangles use each (undirected) edge; a closed surface uses each exactly twice.
    Keys: the edge's two vertices (rounded to ``decimals``), in lexicographic order."""
    rounded = np.round(mesh.triangles_m, decimals)
    a = rounded[:, [0, 1, 2]].reshape(-1, 3)
    b = rounded[:, [1, 2, 0]].reshape(-1, 3)
    # lexicographic a > b -> swap, so each undirected edge has one key
    greater = np.zeros(len(a), dtype=bool)
    decided = np.zeros(len(a), dtype=bool)
    for k in range(3):
        greater |= ~decided & (a[:, k] > b[:, k])
        decided |= a[:, k] != b[:, k]
    lo, hi = np.where(greater[:, None], b, a), np.where(greater[:, None], a, b)
    keys, counts = np.unique(np.hstack([lo, hi]), axis=0, return_counts=True)
    return {(tuple(k[:3]), tuple(k[3:])): int(n) for k, n in zip(keys.tolist(), counts)}


def nearest_triangle(
    centroids_m: np.ndarray, triangle_body: np.ndarray, points_m: np.ndarray, bodies: Sequence[int] | np.ndarray
) -> np.ndarray:
    """Index of the triangle of the given body whose centroid is nearest to each point (N, 3);
    -1 where the body has no triangle.

    Maps contact points of the fixed-sphere bumps (and of the flat primitive plane) onto the
    plate STL, so both engine representations give a per-triangle wear table.
    """
    from scipy.spatial import cKDTree

    centroids_m = np.asarray(centroids_m, dtype=float).reshape(-1, 3)
    triangle_body = np.asarray(triangle_body, dtype=int)
    points_m = np.asarray(points_m, dtype=float).reshape(-1, 3)
    bodies = np.asarray(bodies, dtype=int)
    out = np.full(len(points_m), -1, dtype=int)
    for body in np.unique(bodies):
        ids = np.flatnonzero(triangle_body == body)
        if len(ids) == 0:
            continue
        sel = np.flatnonzero(bodies == body)
        _, nearest = cKDTree(centroids_m[ids]).query(points_m[sel])
        out[sel] = ids[nearest]
    return out
