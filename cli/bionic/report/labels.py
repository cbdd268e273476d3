"""Human labels with units for the variable names the pipeline writes.

The CSVs keep the variable names (a script reads them); the page and the figures show these
labels. `label(name)` gives "Normal force per contact patch (N)"; a name without an entry falls
back to a readable form of the name with the unit taken from its suffix (`_N` -> N, `_m3` -> m³),
so a new metric never shows up as a raw identifier.
"""

from __future__ import annotations

import re

import pandas as pd

from bionic.metrics.mechanisms import registry as mechanisms
from bionic.units import unit_suffix, unit_text

#: variable name -> (what it is, unit); unit "" = dimensionless, None = not a quantity
LABELS: dict[str, tuple[str, str | None]] = {
    # sliding metrics (metrics.json, results.csv)
    "normal_force_total_mean_N": ("Mean total normal force on the stalk", "N"),
    "normal_force_per_contact_mean_N": ("Normal force per contact", "N"),
    "normal_force_per_patch_mean_N": ("Normal force per contact patch", "N"),
    "normal_force_contacts_mean_N": ("Summed contact normal force", "N"),
    "normal_force_flat_mean_N": ("Normal force on the flat plate", "N"),
    "normal_force_bumps_mean_N": ("Normal force on the bumps", "N"),
    "normal_force_std_N": ("Normal force, standard deviation", "N"),
    "normal_force_max_N": ("Normal force, maximum", "N"),
    "normal_force_min_N": ("Normal force, minimum", "N"),
    "contacts_mean": ("Contacts (mean number)", ""),
    "contacts_flat_mean": ("Contacts with the flat plate (mean number)", ""),
    "contacts_bumps_mean": ("Contacts with bumps (mean number)", ""),
    "contact_patches_mean": ("Contact patches (mean number)", ""),
    "contact_time_fraction": ("Fraction of time in contact", ""),
    "friction_force_mean_N": ("Mean friction force", "N"),
    "friction_coefficient": ("Friction coefficient", ""),
    "sliding_distance_m": ("Sliding distance", "m"),
    "vibration_amplitude_m": ("Vibration amplitude of the stalk", "m"),
    "vibration_frequency_Hz": ("Dominant vibration frequency", "Hz"),
    "vibration_com_amplitude_m": ("Vibration amplitude of the stalk's centre of mass", "m"),
    "vibration_com_frequency_Hz": ("Dominant frequency of the centre of mass", "Hz"),
    "vibration_frequency_resolution_Hz": ("Frequency resolution of the vibration spectrum", "Hz"),
    "archard_volume_m3": ("Archard wear volume (simulated window)", "m³"),
    "archard_expected_m3": ("Archard volume expected from load x distance", "m³"),
    "archard_volume_mm3": ("Archard wear volume over the test duration", "mm³"),
    "archard_volume_test_mm3": ("Archard wear volume over the test duration", "mm³"),
    "archard_depth_m": ("Archard wear depth (simulated window)", "m"),
    "archard_mass_loss_mg": ("Mass loss from the Archard volume", "mg"),
    "mass_loss_mg": ("Mass loss over the test duration", "mg"),
    "mass_loss_std_mg": ("Mass loss, standard deviation", "mg"),
    "finnie_integral_N_m": ("Finnie erosion integral", "N m"),
    "contact_time_s": ("Time in contact", "s"),
    "load_N": ("Applied load", "N"),
    "stalk_weight_N": ("Stalk weight", "N"),
    "n_bumps": ("Number of bumps", ""),
    "bump_diameter_m": ("Bump diameter", "m"),
    "bump_pitch_m": ("Bump pitch (centre to centre)", "m"),
    "steady_time_s": ("Steady sliding time simulated", "s"),
    "test_duration_h": ("Wear test duration", "h"),
    "timestep_s": ("Time step", "s"),
    "speed_m_per_s": ("Sliding speed", "m/s"),
    "stroke_m": ("Stroke", "m"),
    "archard_K": ("Archard wear coefficient K", ""),
    "hardness_Pa": ("Plate hardness H", "Pa"),
    "seed": ("Placement seed", None),
    # design factors (study fields and their short names)
    "D": ("Bump diameter D", "mm"),
    "S": ("Bump spacing S", "mm"),
    "plate.bump_diameter_mm": ("Bump diameter D", "mm"),
    "plate.bump_spacing_mm": ("Bump spacing S", "mm"),
    # calibration
    "k_n": ("Bond normal stiffness k_n", "N/m³"),
    "k_t": ("Bond tangential stiffness k_t", "N/m³"),
    "E_eq_Pa": ("Equivalent elastic modulus E_eq", "Pa"),
    "normal_stiffness_N_per_m3": ("Bond normal stiffness k_n", "N/m³"),
    "tangential_stiffness_N_per_m3": ("Bond tangential stiffness k_t", "N/m³"),
    # Fig. 9 series
    "time_s": ("Time from the start of the steady window", "s"),
    "normal_force_N": ("Normal force on the stalk", "N"),
    "displacement_mm": ("Stalk normal displacement about its trend", "mm"),
    "frequency_Hz": ("Frequency", "Hz"),
    "amplitude_mm": ("Amplitude", "mm"),
    "change_percent": ("Change bumped vs smooth", "%"),
    "x_mm": ("x", "mm"),
    "y_mm": ("y", "mm"),
}

# "Which plate" table (bionic.report.plates): the two responses' columns, for the units they can carry
_ROLES = {"force": "Force response", "wear": "Wear response"}
for _role, _what in _ROLES.items():
    for _suffix, _unit in (("_N", "N"), ("_mg", "mg"), ("", "")):
        LABELS[f"{_role}_predicted{_suffix}"] = (f"{_what}, predicted", _unit)
        LABELS[f"{_role}_interval_low{_suffix}"] = (f"{_what}, 95 % PI low", _unit)
        LABELS[f"{_role}_interval_high{_suffix}"] = (f"{_what}, 95 % PI high", _unit)
        LABELS[f"{_role}_confirmed{_suffix}"] = (f"{_what}, confirmation runs' mean (smooth: its run)", _unit)
        LABELS[f"{_role}_predicted_interval{_suffix}"] = (f"{_what}, predicted [95 % PI]", _unit)
    LABELS[f"{_role}_change_predicted_percent"] = (f"{_what}, predicted change vs smooth", "%")
    LABELS[f"{_role}_change_confirmed_percent"] = (f"{_what}, confirmed change vs smooth", "%")
    LABELS[f"{_role}_change_vs_smooth_percent"] = (f"{_what}, change vs smooth: runs (predicted)", "%")
LABELS.update(
    {
        "D_mm": ("Bump diameter D", "mm"),
        "S_mm": ("Bump spacing S", "mm"),
        "confirmation_runs": ("Confirmation runs", ""),
        "on_edge": ("On the edge of the design region", None),
        "plate": ("Plate", None),
        "role": ("Response", None),
        "value": ("Value", None),
    }
)
_IDENT = re.compile(r"^[A-Za-z][A-Za-z0-9_.]*$")


def _entry(name: str) -> tuple[str, str | None] | None:
    """The label entry of a name: LABELS, else the wear laws' columns (asked when needed, so a law
    registered later is labelled too)."""
    return LABELS.get(name) or mechanisms.labels().get(name)


def unit(name: str) -> str:
    """The unit of a variable name ("" when dimensionless or unknown)."""
    entry = _entry(name)
    return (entry[1] or "") if entry else unit_text(name)


def describe(name: str) -> str:
    """What the variable is, without its unit."""
    entry = _entry(name)
    if entry:
        return entry[0]
    curve = mechanisms.curve_label(name)  # a wear law's response-curve column
    if curve is not None:
        return curve
    suffix = unit_suffix(name)
    stem = name[: -len(suffix) - 1] if suffix else name
    text = stem.replace(".", " ").replace("_", " ").strip()
    return text[:1].upper() + text[1:] if text else name


def label(name: str) -> str:
    """ "Normal force per contact patch (N)": the human label with its unit."""
    u = unit(name)
    return f"{describe(name)} ({u})" if u else describe(name)


def is_variable(value: object) -> bool:
    """True for an identifier-like string that has a label (e.g. a metric name in a table cell)."""
    return isinstance(value, str) and bool(_IDENT.match(value)) and ("_" in value or _entry(value) is not None)


def display_frame(frame: pd.DataFrame, value_columns: tuple[str, ...] = ("metric", "quantity", "name")) -> pd.DataFrame:
    """A copy of a table for the page: column headers and variable names in the first text
    column(s) replaced by their labels (the CSV on disk keeps the names)."""
    shown = frame.copy()
    for column in value_columns:
        if column in shown.columns:
            shown[column] = shown[column].map(lambda v: label(v) if is_variable(v) else v)
    shown.columns = [
        label(str(c)) if "_" in str(c) or _entry(str(c)) is not None else str(c)[:1].upper() + str(c)[1:]
        for c in shown.columns
    ]
    return shown
