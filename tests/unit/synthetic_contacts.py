"""A small bumped run's contact data made by hand, shared by the wear-law unit tests: 4 slices of
flat contact and two bumps (bodies 3 and 4) over 8 samples with varying forces; bump 4 is first
touched after settling (a fresh track)."""

from __future__ import annotations

import numpy as np
import pandas as pd


def small_bumped_run() -> tuple[pd.DataFrame, np.ndarray, dict, dict]:
    """(contacts, steady steps, the run's setup, its contact parameters)."""
    rows = []
    for k, step in enumerate(range(0, 80, 10)):
        rows += [(step, atom, 0, 0.05 + 0.01 * atom, 0.2) for atom in (1, 2, 3, 4)]
        rows += [(step, 7, 3, 0.08 + 0.01 * k, 0.2)] + ([(step, 9, 4, 0.12, 0.15)] if step >= 10 else [])
    contacts = pd.DataFrame(rows, columns=["step", "atom", "body", "fn_N", "slip_m_per_s"])
    setup = {
        "contact_every": 10,
        "timestep_s": 1e-4,
        "slice_of_atom": list(range(12)),
        "settle_steps": 5,
        "archard_K": 1e-5,
        "hardness_Pa": 1.6e9,
        "steel_density_kg_per_m3": 7850.0,
        "test_duration_h": 240.0,
        "stalk_contact_radius_m": 2.5e-3,
        "bump_radius_m": 1.4875e-3,
        "plate": {"bump_height_m": 1.4875e-3},
        "slice_spacing_m": 0.5e-3,
        "wear_mechanisms": ["load_power"],
        "pressure_exponent": 0.5,
        "engagement_length_m": 1e-3,
        "load_exponent": 2.0,
        # what the smooth plate under the same stalk carries (the run-in's calibration)
        "load_N": 0.25,
        "stalk_weight_N": 0.05,
        "stalk_length_m": 6e-3,
        "speed_m_per_s": 0.2,
    }
    params = {"youngs_Pa": [1e8, 2e11, 2e11], "poisson": [0.3, 0.3, 0.3]}
    return contacts, np.arange(20, 80, 10), setup, params
