"""Cost of a bumped sliding run / a smooth one of the same simulated time, full plate; and
(``--convergence``) the mesh-vs-sphere convergence table of the bump tessellation.

Default mode - the issue's goal: a bumped plate must not make a run much slower than a smooth
one (at most 1.25x).  Measured as the engine's loop time (LIGGGHTS' own "Loop time", so start-up
and mesh loading are excluded) for the default fixed-sphere bumps and, for comparison, the STL
mesh path, each on the whole 100 x 33.3 mm plate (``plate.bumps_in=plate``: every bump of the
design in the run, not only those the stalk can reach).  Runs are serial, one at a time, with a
short simulated time (``--strokes``, ``--stroke-mm``); the ratio is per step, so it does not
depend on the length.

``--convergence`` - the small case of tests/integration/test_sliding_modes.py (12 mm stalk, one
stroke, quick profile, bumps in the swept strip) with fixed-sphere bumps and with STL bumps of
each tessellation in ``--tessellations`` (``u16``: 16 uniform segments, ``t10``: graded rings
with a 10 um chordal tolerance up to ``--fine-angle-deg``), each for the placement seeds in
``--seeds``.  Prints per tessellation: triangles per bump, engine cost per step (and / spheres),
the mean over seeds of the per-contact, per-patch and total normal force, contacts, friction and
Archard volume with the change against the spheres' mean, and the mean number of mesh triangles
a stalk sphere touches on one bump at once (the engine adds one Hertz contact per triangle).

Prints the ratios and one JSON line; note the machine load (printed) when quoting.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
from pathlib import Path
from typing import Any

from bionic.engine.executors import LocalExecutor
from bionic.engine.profile import EngineProfile
from bionic.engine.run import prepare_run
from bionic.kinds.sliding import read_sliding_metrics, sliding_spec
from bionic.study import load_study

#: the integration test's case (test_mesh_and_sphere_bumps_agree...)
CONVERGENCE_CASE = ["plate.kind=bumped", "sliding.stalk_length_mm=12", "sliding.strokes=1"]
#: metrics compared in the convergence table (mean over seeds; change against the spheres)
COMPARED = (
    "normal_force_per_contact_mean_N",
    "normal_force_per_patch_mean_N",
    "normal_force_total_mean_N",
    "contacts_mean",
    "contact_patches_mean",
    "friction_coefficient",
    "archard_volume_m3",
    "vibration_amplitude_m",
)


def run_case(study_overrides: list[str], profile: EngineProfile, workspace: Path, seed: int = 0) -> dict[str, Any]:
    """Run one sliding case (serially); returns its metrics, loop time and steps."""
    study = load_study(None, profile="quick", overrides=study_overrides)
    spec = sliding_spec(study, seed)
    folder = prepare_run(spec, workspace, "bench", profile)
    outcome = LocalExecutor(profile, workers=1, progress=False, timeout_s=3600).run([folder], force=True)[0]
    if not outcome.ok:
        raise SystemExit(f"bench run failed: {outcome.message}")
    steps = spec.params["settle_steps"] + sum(s["steps"] for s in spec.params["strokes"])
    return {
        "folder": folder,
        "loop_s": outcome.engine_loop_time_s,
        "steps": steps,
        "mesh_triangles": spec.mesh_triangles.get("bot", 0),
    }


def triangles_per_contact(folder: Path) -> float:
    """Mean number of mesh triangles in one (stalk sphere, bump) contact over the steady contact
    samples (1 for fixed-sphere bumps)."""
    import pandas as pd

    from bionic.kinds.sliding import CONTACTS_ATOMS, CONTACTS_PAIR, CONTACTS_WALL, PLATE_TRIANGLES_CSV, read_setup
    from bionic.metrics import sliding as sm

    setup = read_setup(folder)
    triangles = pd.read_csv(folder / PLATE_TRIANGLES_CSV)
    contacts = sm.read_contacts(
        folder,
        setup,
        triangles["body"].to_numpy(),
        {"atoms": CONTACTS_ATOMS, "pair": CONTACTS_PAIR, "wall": CONTACTS_WALL},
    )
    contacts = contacts[contacts["step"].isin(sm.Schedule.from_setup(setup).contact_steps())]
    pairs = sm.contact_pairs(contacts)
    bumps = pairs[pairs["body"] > 0]
    return float(bumps["n_elements"].mean()) if len(bumps) else float("nan")


def tessellation_overrides(name: str, fine_angle_deg: float) -> list[str]:
    """``u<N>`` -> uniform rings of N segments; ``t<X>`` -> graded rings, X um chordal tolerance."""
    if name.startswith("u"):
        return ["plate.representation=mesh", "plate.mesh_chord_tolerance_um=0", f"plate.mesh_segments={int(name[1:])}"]
    if name.startswith("t"):
        return [
            "plate.representation=mesh",
            f"plate.mesh_chord_tolerance_um={float(name[1:])}",
            f"plate.mesh_fine_angle_deg={fine_angle_deg}",
        ]
    raise SystemExit(f"--tessellations: {name!r} is neither u<segments> nor t<tolerance_um>")


def convergence(args: argparse.Namespace, profile: EngineProfile) -> dict[str, Any]:
    """The convergence table (printed) and its numbers."""
    seeds = [int(s) for s in args.seeds.split(",")]
    rows: dict[str, dict[str, Any]] = {}
    with tempfile.TemporaryDirectory(prefix="bionic-bench-mesh-") as tmp:
        ws = Path(tmp)
        cases = {"spheres": []} | {
            t: tessellation_overrides(t, args.fine_angle_deg) for t in args.tessellations.split(",")
        }
        for name, overrides in cases.items():
            runs = []
            for seed in seeds:
                result = run_case(CONVERGENCE_CASE + overrides, profile, ws, seed)
                metrics = read_sliding_metrics(result["folder"])
                runs.append(
                    {
                        **{k: metrics[k] for k in COMPARED},
                        "us_per_step": 1e6 * result["loop_s"] / result["steps"],
                        "triangles_per_contact": triangles_per_contact(result["folder"]),
                        "triangles_per_bump": 0.0 if name == "spheres" else cap_triangles(result["folder"]),
                        "mesh_triangles": result["mesh_triangles"],
                        "n_bumps": metrics["n_bumps"],
                    }
                )
                print(
                    f"  {name} seed {seed}: per contact {metrics['normal_force_per_contact_mean_N']:.4f} N, "
                    f"{runs[-1]['us_per_step']:.1f} us/step",
                    flush=True,
                )
            row = {k: statistics.fmean(r[k] for r in runs) for k in runs[0]}
            row["per_contact_std_rel"] = (
                (
                    statistics.stdev(r["normal_force_per_contact_mean_N"] for r in runs)
                    / row["normal_force_per_contact_mean_N"]
                )
                if len(runs) > 1
                else 0.0
            )
            rows[name] = row
    base = rows["spheres"]
    print(f"\nconvergence, {len(seeds)} seed(s) each (12 mm stalk, 1 stroke, D 3 / S 1), load {os.getloadavg()[0]:.2f}")
    print(
        f"{'bumps':>8} {'tri/bump':>8} {'us/step':>8} {'x sph':>6} {'per contact':>15} {'per patch':>15} "
        f"{'total':>14} {'contacts':>14} {'friction':>8} {'Archard':>8} {'tri/contact':>11}"
    )
    for name, row in rows.items():
        per_bump = row["triangles_per_bump"]
        row["cost_over_spheres"] = row["us_per_step"] / base["us_per_step"]
        change = {k: row[k] / base[k] - 1.0 for k in COMPARED}
        row["change"] = change
        print(
            f"{name:>8} {per_bump:8.0f} {row['us_per_step']:8.1f} {row['cost_over_spheres']:6.1f} "
            f"{row['normal_force_per_contact_mean_N']:.4f} {100 * change['normal_force_per_contact_mean_N']:+6.1f}% "
            f"{row['normal_force_per_patch_mean_N']:.4f} {100 * change['normal_force_per_patch_mean_N']:+6.1f}% "
            f"{row['normal_force_total_mean_N']:.4f} {100 * change['normal_force_total_mean_N']:+5.1f}% "
            f"{row['contacts_mean']:6.3f} {100 * change['contacts_mean']:+6.1f}% "
            f"{100 * change['friction_coefficient']:+7.1f}% {100 * change['archard_volume_m3']:+7.1f}% "
            f"{row['triangles_per_contact']:11.2f}"
        )
    print(f"spheres: per-contact scatter over seeds {100 * base['per_contact_std_rel']:.1f} % (1 std)")
    return {"convergence": rows, "seeds": seeds, "fine_angle_deg": args.fine_angle_deg}


def cap_triangles(folder: Path) -> float:
    """Triangles of one bump cap, from the run folder's triangle table of the plate mesh."""
    import pandas as pd

    from bionic.kinds.sliding import PLATE_TRIANGLES_CSV

    path = folder / PLATE_TRIANGLES_CSV
    if not path.is_file():
        return 0.0
    body = pd.read_csv(path)["body"].to_numpy()
    bumps = body[body > 0]
    return float(bumps.size) / len(set(bumps.tolist())) if bumps.size else 0.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--strokes", type=int, default=2)
    parser.add_argument("--stroke-mm", type=float, default=2.0)
    parser.add_argument(
        "--mesh-stroke-mm", type=float, default=0.5, help="stroke of the (slow) mesh runs; the ratio is per step"
    )
    parser.add_argument("--skip-mesh", action="store_true", help="only the fixed-sphere representation")
    parser.add_argument("--convergence", action="store_true", help="the mesh-vs-sphere convergence table instead")
    parser.add_argument(
        "--tessellations", default="u16,t20,t10,t5,t2", help="with --convergence: u<segments>, t<tolerance_um>"
    )
    parser.add_argument(
        "--fine-angle-deg",
        type=float,
        default=25.0,
        help="with --convergence: fine zone of the graded meshes (the case's contacts reach 18 deg)",
    )
    parser.add_argument("--seeds", default="0,1,2", help="with --convergence: placement seeds per case")
    args = parser.parse_args()
    profile = EngineProfile.from_environment()
    profile.version()
    if args.convergence:
        results = convergence(args, profile)
        print(
            json.dumps(
                {"bench": "bumps_convergence", "load_average_1min": os.getloadavg()[0], **results}, default=float
            )
        )
        return
    common = [f"sliding.strokes={args.strokes}", "plate.bumps_in=plate", "sliding.transient_mm=0"]
    results: dict[str, float] = {"load_average_1min": os.getloadavg()[0]}
    with tempfile.TemporaryDirectory(prefix="bionic-bench-bumps-") as tmp:
        ws = Path(tmp)
        cases = {
            "smooth_spheres": ["plate.kind=smooth", f"sliding.stroke_mm={args.stroke_mm}"],
            "bumped_spheres": ["plate.kind=bumped", f"sliding.stroke_mm={args.stroke_mm}"],
        }
        if not args.skip_mesh:
            cases["smooth_mesh"] = [
                "plate.kind=smooth",
                "plate.representation=mesh",
                f"sliding.stroke_mm={args.mesh_stroke_mm}",
            ]
            cases["bumped_mesh"] = [
                "plate.kind=bumped",
                "plate.representation=mesh",
                f"sliding.stroke_mm={args.mesh_stroke_mm}",
            ]
        for name, overrides in cases.items():
            result = run_case(common + overrides, profile, ws)
            results[f"{name}_s_per_step"] = result["loop_s"] / result["steps"]
            results[f"{name}_steps_per_s"] = result["steps"] / result["loop_s"]
            if name.endswith("_mesh"):
                results[f"{name}_triangles"] = float(result["mesh_triangles"])
    ratio = results["bumped_spheres_s_per_step"] / results["smooth_spheres_s_per_step"]
    results["ratio_bumped_over_smooth_spheres"] = ratio
    print(
        f"bumped / smooth, fixed-sphere bumps (default): {ratio:.3f} (goal <= 1.25; "
        f"{results['smooth_spheres_steps_per_s']:.0f} vs {results['bumped_spheres_steps_per_s']:.0f} steps/s)"
    )
    if not args.skip_mesh:
        mesh = results["bumped_mesh_s_per_step"] / results["smooth_spheres_s_per_step"]
        results["ratio_bumped_mesh_over_smooth_spheres"] = mesh
        results["ratio_bumped_mesh_over_bumped_spheres"] = (
            results["bumped_mesh_s_per_step"] / results["bumped_spheres_s_per_step"]
        )
        print(
            f"bumped (STL mesh, {results['bumped_mesh_triangles']:.0f} triangles) / smooth: {mesh:.2f}; "
            f"mesh / fixed spheres: {results['ratio_bumped_mesh_over_bumped_spheres']:.2f} "
            f"({results['bumped_mesh_steps_per_s']:.0f} steps/s)"
        )
    print(f"machine load (1 min): {results['load_average_1min']:.2f}")
    print(json.dumps({"bench": "bumps", **results}))


if __name__ == "__main__":
    main()
