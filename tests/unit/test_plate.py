"""Plate geometry: hexagonal bump layout, STL meshes (triangle counts, watertightness), files."""

from __future__ import annotations

import io
import math

import numpy as np
import pytest
from scipy.spatial import cKDTree

from bionic.errors import StudyError
from bionic.geometry.plate import (
    MAX_CAP_TRIANGLES,
    CapTessellation,
    Region,
    bump_pitch_m,
    cap_rings,
    chordal_errors_m,
    edge_use_counts,
    nearest_triangle,
    plate_geometry,
    plate_mesh,
    rings_for,
    stl_bytes,
    triangle_table,
)
from bionic.study import load_study

MM = 1e-3


def plate(**values):
    overrides = [f"plate.{k}={v}" for k, v in values.items()]
    return load_study(None, overrides=overrides).plate


def brute_force_count(length, width, pitch, r_foot, margin=0.5e-3):
    """Independent count of hexagonal lattice sites (rows along y) whose footprint fits."""
    row_gap = pitch * math.sqrt(3) / 2
    count = 0
    for j in range(-200, 201):
        x = j * row_gap
        if abs(x) + r_foot + margin > length / 2 + 1e-12:
            continue
        shift = pitch / 2 if j % 2 else 0.0
        for i in range(-200, 201):
            y = i * pitch + shift
            if abs(y) + r_foot + margin <= width / 2 + 1e-12:
                count += 1
    return count


def test_pitch_is_diameter_plus_gap_or_the_given_pitch() -> None:
    assert bump_pitch_m(plate(bump_diameter_mm=3.0, bump_spacing_mm=1.0)) == pytest.approx(4.0 * MM)
    assert bump_pitch_m(plate(bump_diameter_mm=3.0, bump_spacing_mm=5.0, spacing_mode="pitch")) == pytest.approx(
        5.0 * MM
    )


def test_overlapping_pitch_is_rejected_naming_the_field() -> None:
    with pytest.raises(StudyError, match=r"plate\.bump_spacing_mm = 1\.0.*bump_diameter_mm"):
        plate(bump_diameter_mm=3.0, bump_spacing_mm=1.0, spacing_mode="pitch")


def test_flattening_must_stay_below_half_the_diameter() -> None:
    with pytest.raises(StudyError, match=r"plate\.bump_flattening_mm = 1\.5"):
        plate(bump_diameter_mm=3.0, bump_flattening_mm=1.5)


@pytest.mark.parametrize("d, s", [(3.0, 1.0), (2.0, 3.0), (4.0, 1.0), (2.975, 1.0)])
def test_full_plate_layout_is_hexagonal_and_inside_the_plate(d: float, s: float) -> None:
    geom = plate_geometry(plate(bump_diameter_mm=d, bump_spacing_mm=s, bumps_in="plate"))
    pitch, r = (d + s) * MM, d / 2 * MM
    xy = geom.centres_xy_m
    # count matches an independent enumeration of the lattice
    assert geom.n_bumps == brute_force_count(100 * MM, 33.3 * MM, pitch, r)
    # every footprint inside the plate, at least the edge margin (0.5 mm) from its edge
    assert np.all(np.abs(xy[:, 0]) + r + 0.5 * MM <= 50 * MM + 1e-12)
    assert np.all(np.abs(xy[:, 1]) + r + 0.5 * MM <= 16.65 * MM + 1e-12)
    # a bump at the centre; nearest neighbour distance = pitch; interior bumps have 6 neighbours
    assert np.min(np.linalg.norm(xy, axis=1)) < 1e-12
    tree = cKDTree(xy)
    dist, _ = tree.query(xy, k=2)
    assert np.allclose(dist[:, 1], pitch, rtol=1e-9)
    interior = (np.abs(xy[:, 0]) < 50 * MM - 2 * pitch) & (np.abs(xy[:, 1]) < 16.65 * MM - 2 * pitch)
    counts = np.array([len(tree.query_ball_point(p, pitch * 1.001)) - 1 for p in xy[interior]])
    assert interior.any() and np.all(counts == 6)
    # rows along y: bumps in a row are one pitch apart in y
    row = xy[np.abs(xy[:, 0]) < 1e-12]
    assert np.allclose(np.diff(np.sort(row[:, 1])), pitch)


def test_rows_along_x_swap_the_lattice() -> None:
    geom = plate_geometry(plate(bumps_in="plate", row_direction="x"))
    row = geom.centres_xy_m[np.abs(geom.centres_xy_m[:, 1]) < 1e-12]
    assert np.allclose(np.diff(np.sort(row[:, 0])), 4 * MM)


def test_swept_strip_keeps_exactly_the_bumps_within_reach() -> None:
    full = plate_geometry(plate(bumps_in="plate"))
    region = Region(-10 * MM, 10 * MM, -3 * MM, 3 * MM)
    reach = 4 * MM
    swept = plate_geometry(plate(bumps_in="swept"), swept=region, reach_m=reach)
    expected = full.centres_xy_m[region.contains(full.centres_xy_m, margin=reach)]
    assert 0 < swept.n_bumps < full.n_bumps
    assert np.allclose(np.sort(swept.centres_xy_m, axis=0), np.sort(expected, axis=0))


def _min_angles_deg(t: np.ndarray) -> np.ndarray:
    a, b, c = (np.linalg.norm(t[:, i] - t[:, j], axis=1) for i, j in ((1, 0), (2, 1), (0, 2)))
    alpha = np.arccos(np.clip((a * a + c * c - b * b) / (2 * a * c), -1, 1))
    beta = np.arccos(np.clip((a * a + b * b - c * c) / (2 * a * b), -1, 1))
    return np.degrees(np.minimum(np.minimum(alpha, beta), np.pi - alpha - beta))


@pytest.mark.parametrize("d, s", [(2.0, 1.0), (2.0, 3.0), (3.0, 1.0), (3.0, 2.0), (4.0, 1.0), (4.0, 3.0), (2.975, 1.0)])
def test_full_plate_mesh_has_no_sliver_the_engine_would_refuse(d: float, s: float) -> None:
    """LIGGGHTS refuses angles below 0.057 deg and warns below 0.5 deg: none over the design range."""
    mesh = plate_mesh(plate_geometry(plate(bump_diameter_mm=d, bump_spacing_mm=s, bumps_in="plate")), 12)
    assert _min_angles_deg(mesh.triangles_m).min() > 0.5


def test_smooth_plate_has_no_bumps_and_two_triangles() -> None:
    geom = plate_geometry(plate(kind="smooth"))
    mesh = plate_mesh(geom)
    assert geom.n_bumps == 0 and geom.top_m == 0.0
    assert mesh.n_triangles == 2
    assert mesh.areas_m2().sum() == pytest.approx(100 * 33.3 * MM**2, rel=1e-12)


@pytest.mark.parametrize("segments", [8, 16, 24])
def test_uniform_caps_have_the_expected_triangle_count_and_the_flat_part_the_exact_area(segments: int) -> None:
    geom = plate_geometry(plate(bumps_in="plate", mesh_segments=segments, mesh_chord_tolerance_um=0))
    mesh = plate_mesh(geom, segments)
    rings = rings_for(segments)
    per_bump = segments * (2 * rings - 1)
    for k in range(geom.n_bumps):
        assert np.count_nonzero(mesh.body == k + 1) == per_bump
    flat_area = mesh.areas_m2()[mesh.body == 0].sum()
    polygon = 0.5 * segments * geom.footprint_radius_m**2 * math.sin(2 * math.pi / segments)
    assert flat_area == pytest.approx(geom.length_m * geom.width_m - geom.n_bumps * polygon, rel=1e-9)
    # bump tops at D/2, everything else at or below
    assert mesh.triangles_m[..., 2].max() == pytest.approx(1.5 * MM)
    assert mesh.triangles_m[..., 2].min() == pytest.approx(0.0)


@pytest.mark.parametrize("tolerance_um, fine_deg", [(20.0, 40.0), (10.0, 40.0), (5.0, 25.0)])
def test_graded_caps_have_the_ring_triangle_count_and_the_flat_part_the_exact_area(
    tolerance_um: float, fine_deg: float
) -> None:
    """A graded cap is an apex fan over ring 1 plus one band per pair of rings; a band between
    rings of n and m vertices has n + m triangles (each vertex starts one)."""
    geom = plate_geometry(plate(bumps_in="plate", mesh_chord_tolerance_um=tolerance_um, mesh_fine_angle_deg=fine_deg))
    mesh = plate_mesh(geom, 16)
    _, counts = cap_rings(geom.bump_radius_m, 0.0, 16, geom.tessellation)
    per_bump = counts[0] + int(np.sum(counts[:-1] + counts[1:]))
    assert counts[0] == 6 and counts[-1] == 16  # a hexagon around the apex; the footprint as before
    for k in range(geom.n_bumps):
        assert np.count_nonzero(mesh.body == k + 1) == per_bump
    flat_area = mesh.areas_m2()[mesh.body == 0].sum()
    polygon = 0.5 * 16 * geom.footprint_radius_m**2 * math.sin(2 * math.pi / 16)
    assert flat_area == pytest.approx(geom.length_m * geom.width_m - geom.n_bumps * polygon, rel=1e-9)
    assert mesh.triangles_m[..., 2].max() == pytest.approx(1.5 * MM)


def _bump_triangles(geom, mesh, k: int) -> np.ndarray:
    return mesh.triangles_m[mesh.body == k + 1]


def _polar_deg(points: np.ndarray, centre: np.ndarray) -> np.ndarray:
    d = points - centre
    return np.degrees(np.arccos(np.clip(d[..., 2] / np.linalg.norm(d, axis=-1), -1.0, 1.0)))


@pytest.mark.parametrize(
    "d, f, tolerance_um, fine_deg",
    [
        (3.0, 0.0, 10.0, 40.0),
        (3.0, 0.0, 2.0, 25.0),
        (2.0, 0.0, 5.0, 60.0),
        (4.0, 0.0, 3.0, 30.0),
        (3.0, 0.5, 5.0, 40.0),
        (2.975, 0.0, 1.0, 20.0),
        (3.0, 0.0, 5.0, 90.0),
    ],
)
def test_graded_cap_vertices_lie_on_the_sphere_and_facets_within_the_tolerance_where_the_stalk_touches(
    d: float, f: float, tolerance_um: float, fine_deg: float
) -> None:
    """Every cap vertex on the bump's sphere (facets inside it); within the fine zone (polar
    angle from the apex up to mesh_fine_angle_deg) no facet is farther than the tolerance from
    the sphere (exact distance, relative 1e-9), and the tolerance is used (worst facet above 70 %
    of it: the mesh is not needlessly fine)."""
    geom = plate_geometry(
        plate(
            bump_diameter_mm=d, bump_flattening_mm=f, mesh_chord_tolerance_um=tolerance_um, mesh_fine_angle_deg=fine_deg
        ),
        swept=Region(-1 * MM, 1 * MM, -1 * MM, 1 * MM),
    )
    mesh = plate_mesh(geom, 16)
    centre = geom.sphere_centres_m()[0]
    tris = _bump_triangles(geom, mesh, 0)
    assert np.allclose(np.linalg.norm(tris - centre, axis=2), geom.bump_radius_m, rtol=1e-9)
    errors = chordal_errors_m(tris, centre, geom.bump_radius_m)
    assert errors.min() >= -1e-15  # no facet outside the sphere
    in_zone = _polar_deg(tris, centre).max(axis=1) <= fine_deg + 1e-9
    assert in_zone.sum() >= 6
    worst = errors[in_zone].max()
    assert worst <= tolerance_um * 1e-6 * (1 + 1e-9)
    assert worst >= 0.7 * tolerance_um * 1e-6
    # the apex is a vertex of a hexagonal fan
    apex = np.array([centre[0], centre[1], geom.bump_height_m])
    assert np.count_nonzero(np.all(np.isclose(tris, apex, rtol=0, atol=1e-12), axis=2).any(axis=1)) == 6


def test_uniform_16_segment_caps_lie_up_to_50_um_inside_the_sphere() -> None:
    """The old default (documented in docs/sliding.md): 16 segments around a 3 mm bump, facets up
    to 56 um inside the sphere, 29 um already in the apex fan where the stalk touches."""
    geom = plate_geometry(plate(mesh_chord_tolerance_um=0), swept=Region(-1 * MM, 1 * MM, -1 * MM, 1 * MM))
    mesh = plate_mesh(geom, 16)
    centre = geom.sphere_centres_m()[0]
    tris = _bump_triangles(geom, mesh, 0)
    errors = chordal_errors_m(tris, centre, geom.bump_radius_m)
    apex_fan = _polar_deg(tris, centre).max(axis=1) <= 22.5 + 1e-9
    r = geom.bump_radius_m
    # the fan triangle's circumcircle through the apex and two ring-1 vertices (22.5 deg off the pole)
    assert errors[apex_fan].max() == pytest.approx(r - math.sqrt(r * r - _fan_circumradius(r) ** 2), rel=1e-9)
    assert errors[apex_fan].max() > 25e-6 and 50e-6 < errors.max() < 60e-6


def _fan_circumradius(r: float) -> float:
    a = np.array([0.0, 0.0, r])
    t = math.radians(22.5)
    b = np.array([r * math.sin(t), 0.0, r * math.cos(t)])
    c = np.array(
        [r * math.sin(t) * math.cos(2 * math.pi / 16), r * math.sin(t) * math.sin(2 * math.pi / 16), r * math.cos(t)]
    )
    ab, bc, ca = np.linalg.norm(b - a), np.linalg.norm(c - b), np.linalg.norm(a - c)
    return ab * bc * ca / (2 * np.linalg.norm(np.cross(b - a, c - a)))


def test_chordal_error_of_a_small_inscribed_triangle_is_its_circumradius_squared_over_2R() -> None:
    r, rho = 1.5e-3, 0.1e-3
    z = math.sqrt(r * r - rho * rho)
    tri = np.array([[[rho * math.cos(a), rho * math.sin(a), z] for a in (0.0, 2 * math.pi / 3, 4 * math.pi / 3)]])
    assert chordal_errors_m(tri, np.zeros(3), r)[0] == pytest.approx(r - z, rel=1e-9)
    assert r - z == pytest.approx(rho * rho / (2 * r), rel=1e-2)
    # an obtuse triangle: the deepest point is the middle of its longest edge
    obtuse = np.array([[[-rho, 0.0, z], [rho, 0.0, z], [0.0, 0.1 * rho, math.sqrt(r * r - 0.01 * rho * rho)]]])
    edge_mid = np.array([0.0, 0.0, z])
    assert chordal_errors_m(obtuse, np.zeros(3), r)[0] == pytest.approx(r - np.linalg.norm(edge_mid), rel=1e-9)


def test_the_worst_facet_error_follows_the_tolerance_and_the_fine_triangles_its_inverse() -> None:
    """Chordal error ~ edge^2 / R: an 8 x smaller tolerance gives an 8 x smaller worst facet error
    and about 8 x the triangles in the fine zone (within 30 %: whole rings)."""
    errors, counts = [], []
    for tol in (4.0, 0.5):
        geom = plate_geometry(
            plate(mesh_chord_tolerance_um=tol, mesh_fine_angle_deg=30), swept=Region(-1 * MM, 1 * MM, -1 * MM, 1 * MM)
        )
        assert geom.tessellation == CapTessellation(tol * 1e-6, math.radians(30))
        tris = _bump_triangles(geom, plate_mesh(geom, 16), 0)
        centre = geom.sphere_centres_m()[0]
        zone = _polar_deg(tris, centre).max(axis=1) <= 30 + 1e-9
        errors.append(chordal_errors_m(tris[zone], centre, geom.bump_radius_m).max())
        counts.append(int(zone.sum()))
    assert errors[0] / errors[1] == pytest.approx(8.0, rel=0.3)
    assert counts[1] / counts[0] == pytest.approx(8.0, rel=0.3)


def test_tessellation_fields_are_validated_naming_the_field() -> None:
    with pytest.raises(StudyError, match=r"plate\.mesh_chord_tolerance_um = 0\.1"):
        plate(mesh_chord_tolerance_um=0.1)
    with pytest.raises(StudyError, match=r"plate\.mesh_fine_angle_deg"):
        plate(mesh_fine_angle_deg=0)
    with pytest.raises(StudyError, match=r"plate\.mesh_chord_tolerance_um = 0\.2: \d+ triangles per bump"):
        geom = plate_geometry(
            plate(mesh_chord_tolerance_um=0.2, mesh_fine_angle_deg=90, bump_diameter_mm=4.0),
            swept=Region(-1 * MM, 1 * MM, -1 * MM, 1 * MM),
        )
        plate_mesh(geom, 16)
    assert MAX_CAP_TRIANGLES >= 10000


def test_top_surface_is_open_only_along_the_plate_outline() -> None:
    geom = plate_geometry(plate(bumps_in="plate"))
    counts = edge_use_counts(plate_mesh(geom, 12))
    border = [edge for edge, n in counts.items() if n == 1]
    assert set(counts.values()) == {1, 2}
    for a, b in border:  # every open edge lies on the plate rectangle
        for x, y, z in (a, b):
            assert z == 0.0 and (abs(abs(x) - 0.05) < 1e-12 or abs(abs(y) - 0.01665) < 1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["smooth", "bumped"])
def test_solid_plate_is_watertight_with_the_right_volume(kind: str) -> None:
    from stl import mesh as stl_mesh

    geom = plate_geometry(plate(kind=kind, bumps_in="plate"))
    solid = plate_mesh(geom, 8, solid=True)
    assert set(edge_use_counts(solid).values()) == {2}
    loaded = stl_mesh.Mesh.from_file("plate.stl", fh=io.BytesIO(stl_bytes(solid, binary=True)))
    assert loaded.is_closed(exact=True)
    volume_mm3 = loaded.get_mass_properties()[0]
    exact = (geom.length_m * geom.width_m * geom.thickness_m + geom.n_bumps * geom.bump_volume_m3()) / MM**3
    # the tessellated caps are inscribed in the spheres: a little less volume, never more
    slab = geom.length_m * geom.width_m * geom.thickness_m / MM**3
    assert volume_mm3 <= exact * (1 + 1e-6)
    if geom.n_bumps:
        cap_error = (exact - volume_mm3) / (exact - slab)
        assert 0 < cap_error < 0.25
    else:
        assert volume_mm3 == pytest.approx(exact, rel=1e-6)


def test_finer_tessellation_converges_to_the_sphere_volume() -> None:
    geom = plate_geometry(
        plate(bumps_in="swept", mesh_chord_tolerance_um=0), swept=Region(-3 * MM, 3 * MM, -3 * MM, 3 * MM), reach_m=0.0
    )
    errors = []
    for segments in (8, 16, 32):
        solid = plate_mesh(geom, segments, solid=True)
        t = solid.triangles_m
        volume = np.sum(np.einsum("ij,ij->i", t[:, 0], np.cross(t[:, 1], t[:, 2]))) / 6.0
        slab = geom.length_m * geom.width_m * geom.thickness_m
        errors.append(
            abs(geom.n_bumps * geom.bump_volume_m3() - (volume - slab)) / (geom.n_bumps * geom.bump_volume_m3())
        )
    # second-order convergence: halving the facet size cuts the volume error about four times
    assert errors[0] / errors[1] > 3.0 and errors[1] / errors[2] > 3.0


@pytest.mark.parametrize("tolerance_um", [0.0, 10.0])
def test_flattened_bumps_are_lower_caps_of_the_same_sphere(tolerance_um: float) -> None:
    geom = plate_geometry(plate(bump_flattening_mm=0.5, bumps_in="plate", mesh_chord_tolerance_um=tolerance_um))
    assert geom.bump_height_m == pytest.approx(1.0 * MM)
    assert np.allclose(geom.sphere_centres_m()[:, 2], -0.5 * MM)
    mesh = plate_mesh(geom, 16)
    caps = mesh.triangles_m[mesh.body > 0]
    centres = geom.sphere_centres_m()[mesh.body[mesh.body > 0] - 1]
    radii = np.linalg.norm(caps - centres[:, None, :], axis=2)
    assert np.allclose(radii, 1.5 * MM, rtol=1e-9)  # every cap vertex lies on the bump's sphere
    assert caps[..., 2].max() == pytest.approx(1.0 * MM)


def test_ascii_stl_round_trips_in_millimetres() -> None:
    from stl import mesh as stl_mesh

    geom = plate_geometry(plate(), swept=Region(-5 * MM, 5 * MM, -4 * MM, 4 * MM), reach_m=2 * MM)
    mesh = plate_mesh(geom, 12)
    data = stl_bytes(mesh, "bionic_plate")
    assert data.startswith(b"solid bionic_plate")
    loaded = stl_mesh.Mesh.from_file("plate.stl", fh=io.BytesIO(data))
    assert len(loaded.vectors) == mesh.n_triangles
    assert np.allclose(loaded.vectors, mesh.triangles_m / MM, atol=1e-5)


def test_the_ascii_stl_is_byte_for_byte_numpy_stls() -> None:
    """stl_bytes writes the ASCII STL itself (numpy-stl's Python writer was most of a mesh plate's
    set-up): the bytes are numpy-stl's own, so no run's plate.stl (and run hash) changes."""
    from stl import Mode
    from stl import mesh as stl_mesh

    geom = plate_geometry(plate(), swept=Region(-5 * MM, 5 * MM, -4 * MM, 4 * MM), reach_m=2 * MM)
    for mesh in (plate_mesh(geom, 12), plate_mesh(geom, 8, solid=True)):
        solid = stl_mesh.Mesh(np.zeros(mesh.n_triangles, dtype=stl_mesh.Mesh.dtype), remove_empty_areas=False)
        solid.vectors[:] = mesh.triangles_m / MM
        solid.update_normals()
        theirs = io.BytesIO()
        solid.save("bionic_plate", fh=theirs, mode=Mode.ASCII, update_normals=False)
        assert stl_bytes(mesh, "bionic_plate") == theirs.getvalue()


def test_too_close_bumps_refuse_a_cracked_mesh() -> None:
    geom = plate_geometry(plate(bump_diameter_mm=3.0, bump_spacing_mm=3.0, spacing_mode="pitch", bumps_in="plate"))
    with pytest.raises(StudyError, match="plate.bump_spacing_mm"):
        plate_mesh(geom, 16)


def test_triangle_table_and_nearest_triangle_map_points_onto_their_body() -> None:
    geom = plate_geometry(plate(), swept=Region(-4 * MM, 4 * MM, -4 * MM, 4 * MM), reach_m=0.0)
    mesh = plate_mesh(geom, 16)
    table = triangle_table(mesh)
    assert list(table["triangle"]) == list(range(mesh.n_triangles))
    centre = geom.sphere_centres_m()[0]
    top = centre + np.array([0.0, 0.0, geom.bump_radius_m])
    idx = nearest_triangle(table[["x_m", "y_m", "z_m"]].to_numpy(), table["body"].to_numpy(), [top], [1])
    assert table["body"][idx[0]] == 1
    assert np.linalg.norm(table.loc[idx[0], ["x_m", "y_m"]].to_numpy(dtype=float) - centre[:2]) < geom.bump_radius_m / 2
    flat = nearest_triangle(table[["x_m", "y_m", "z_m"]].to_numpy(), table["body"].to_numpy(), [[0.04, 0.01, 0.0]], [0])
    assert table["body"][flat[0]] == 0
