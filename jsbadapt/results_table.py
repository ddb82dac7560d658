"""The table of a campaign's results: one row a case, one type a column, written as
``results.csv`` and (with pyarrow, ``pip install 'jsbadapt[parquet]'``) ``results.parquet``.

:data:`COLUMNS` is the schema: every campaign's table has all its columns, in its order, and a
value that does not apply to a case (the theta error of a (phi, alpha, beta) maneuver, the
saturation of a surrogate without surface limits, a setting left to its default, a figure of a
case that raised) is null: an empty cell in the CSV, never an empty string or NaN in a number
column. The CSV's floats are Python's shortest round-trip repr, so both files hold the same values.
"""

from __future__ import annotations

import csv
import math
import os
from pathlib import Path


FLOAT, INT, BOOL, STRING = "float64", "int64", "bool", "string"

# every output of every output set (jsbadapt.outputs.OUTPUT_SETS): alpha and theta apart
OUTPUT_NAMES = ("phi", "alpha", "theta", "beta")
SURFACES = ("da", "dr", "de")

# (name, type, description): a case's settings as the campaign gave them, null where it left the default
SETTINGS = (
    ("plant", STRING, "jsbsim or surrogate"),
    ("aircraft", STRING, "aircraft name"),
    ("maneuver", STRING, "maneuver name or file"),
    ("fc", STRING, "flight condition (null: the maneuver's)"),
    ("rate_hz", FLOAT, "loop rate, Hz (null: 1000)"),
    ("initial_wu_fraction", FLOAT, "initial control-effectiveness estimates, fraction of the FC1 set's "
                                   "(null: 0.5 for the plain law on JSBSim, else 0.1)"),
    ("projection", BOOL, "Remark 1's projection (null: on)"),
    ("command_filter", BOOL, "the constraint-aware law (null: off)"),
    ("oracle", BOOL, "every estimate at the truth: the surrogate's, on JSBSim the set identified at the case's "
                     "condition (null: off)"),
    ("turbulence", STRING, "JSBSim turbulence: light, moderate or severe (null: none)"),
    ("turbulence_seed", INT, "JSBSim turbulence seed"),
    ("duration_s", FLOAT, "duration, s (null: the maneuver's)"),
    ("autothrottle", BOOL, "JSBSim autothrottle (null: on)"),
    ("sampled", BOOL, "the law sampled on the surrogate (null: continuous)"),
    ("surface_limits", BOOL, "the surrogate with the aircraft's surface limits (null: off)"),
    ("wind_n_fps", FLOAT, "JSBSim steady wind, north, ft/s"),
    ("wind_e_fps", FLOAT, "JSBSim steady wind, east, ft/s"),
    ("wind_d_fps", FLOAT, "JSBSim steady wind, down, ft/s"),
    ("fdm_rate_hz", FLOAT, "JSBSim's rate, Hz (null: 1000, or the next multiple of rate_hz above it)"),
    ("adaptation", STRING, "the estimates' update: lyapunov (the paper's) or ls (least squares) (null: lyapunov)"),
    ("gust_fps", FLOAT, "JSBSim 1-cosine gust magnitude, ft/s (null: none)"),
    ("gust_start_s", FLOAT, "the gust's start, s (null: 1)"),
    ("gust_direction_n", FLOAT, "the gust's direction, north component (null: lateral, 0,1,0)"),
    ("gust_direction_e", FLOAT, "the gust's direction, east component"),
    ("gust_direction_d", FLOAT, "the gust's direction, down component"),
    ("gust_rise_s", FLOAT, "the gust's rise time, s (null: 0.5)"),
    ("gust_steady_s", FLOAT, "the gust's steady time, s (null: 0)"),
    ("gust_fall_s", FLOAT, "the gust's fall time, s (null: 0.5)"),
    *((f"sensor_noise_{n}", FLOAT, f"sensor noise on {n.split('_')[0]}, one standard deviation (null: none)")
      for n in ("p_deg_s", "q_deg_s", "r_deg_s", "alpha_deg", "beta_deg", "phi_deg", "theta_deg")),
    ("sensor_delay_s", FLOAT, "sensor delay, s"),
    ("sensor_seed", INT, "sensor noise seed"),
    ("record_hz", FLOAT, "timeseries rate, Hz"),
    ("draw", INT, "Monte Carlo draw"),
    ("seed", INT, "Monte Carlo seed"),
    ("params_rel", FLOAT, "Monte Carlo: surrogate truth x U(1 - r, 1 + r)"),
    ("estimates_rel", FLOAT, "Monte Carlo: initial estimates x U(1 - r, 1 + r)"),
    ("fc_rel", FLOAT, "Monte Carlo: Mach (JSBSim) or V (surrogate) x U(1 - r, 1 + r)"),
)
# settings that are no column: the gains are the campaign's, one table for every case
NOT_COLUMNS = {"law"}
SENSOR_NOISE = tuple(name for name, _, _ in SETTINGS if name.startswith("sensor_noise_"))
# settings of three numbers, each in three columns
TRIPLES = {"wind_ned_fps": ("wind_n_fps", "wind_e_fps", "wind_d_fps"),
           "gust_direction_ned": ("gust_direction_n", "gust_direction_e", "gust_direction_d"),
           "gust_durations_s": ("gust_rise_s", "gust_steady_s", "gust_fall_s")}

FIGURES = (
    *((f"e_max_{n}_deg", FLOAT, f"largest |error| of {n}, deg") for n in OUTPUT_NAMES),
    *((f"u_max_{s}_deg", FLOAT, f"largest |deflection| asked of {s} from trim, deg") for s in SURFACES),
    ("p_max_deg_s", FLOAT, "largest |roll rate|, deg/s"),
    *((f"final_error_{n}_deg", FLOAT, f"|error| of {n} at the last sample, deg") for n in OUTPUT_NAMES),
)

COLUMNS = (
    ("case_id", STRING, "the case's id (its tags and a hash of its settings)"),
    *SETTINGS,
    ("outputs", STRING, "output set flown: phi-alpha-beta or phi-theta-beta"),
    ("turbulence_height_ft", FLOAT, "the height above the ground whose turbulence JSBSim flew, ft (null: none)"),
    ("flown_by", STRING, "digest of the package, JSBSim's version, the aircraft folder and the maneuver file "
                         "that flew it"),
    *FIGURES,
    ("saturation_max", FLOAT, "largest share of steps any surface sat at a position or rate limit"),
    ("saturation_position_max", FLOAT, "largest share of steps a surface sat at its position limit"),
    ("saturation_rate_max", FLOAT, "largest share of steps a surface moved at its rate limit"),
    ("diverged", BOOL, "the run stopped on a guard"),
    ("diverged_at_s", FLOAT, "time it stopped, s"),
    ("reason", STRING, "why it stopped"),
    ("error", STRING, "the exception of a case that raised"),
    ("passed", BOOL, "met the campaign's bounds"),
    ("broken", STRING, "the bounds it broke, '; ' between them"),
)
TYPES = {name: kind for name, kind, _ in COLUMNS}


def fits(kind: str, value) -> bool:
    """Whether a value given in a campaign file is one of a column's type (an int is a float)."""
    if kind == BOOL:
        return isinstance(value, bool)
    if kind == STRING:
        return isinstance(value, str)
    number = (int, float) if kind == FLOAT else int
    return isinstance(value, number) and not isinstance(value, bool)


def _cell(kind: str, value):
    """A value as its column's type; None for null (NaN too: a figure of a run with no sample)."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return None
    if kind == FLOAT:
        return float(value)
    if kind == INT:
        return int(value)
    if kind == BOOL:
        return bool(value)
    return str(value) or None      # an empty string is no value: the CSV could not tell them apart


def row(summary: dict) -> dict:
    """One case's row: every column of :data:`COLUMNS`, in order, None for null."""
    settings = dict(summary["settings"])
    for key, columns in TRIPLES.items():
        if settings.get(key) is not None:
            settings.update(zip(columns, settings.pop(key)))
    noise = settings.pop("sensor_noise_deg", None)
    if noise is not None:        # one for every state, or one a state
        settings.update(zip(SENSOR_NOISE, noise * 7 if isinstance(noise, list) and len(noise) == 1 else
                            noise if isinstance(noise, list) else [noise] * 7))
    values = {"case_id": summary["case_id"], **{k: settings.get(k) for k, _, _ in SETTINGS}}
    outputs = summary.get("outputs")
    if outputs:
        values["outputs"] = "-".join(outputs)
    for key, names in (("e_max", outputs), ("u_max", SURFACES), ("final_error", outputs)):
        for name, v in zip(names or (), summary.get(f"{key}_deg") or ()):
            values[f"{key}_{name}_deg"] = v
    values["p_max_deg_s"] = summary.get("p_max_deg_s")
    values["turbulence_height_ft"] = summary.get("turbulence_height_ft")
    values["flown_by"] = summary.get("flown_by")
    sat = summary.get("saturation")
    if sat:
        values["saturation_position_max"] = max(sat["position"])
        values["saturation_rate_max"] = max(sat["rate"])
        values["saturation_max"] = max(values["saturation_position_max"], values["saturation_rate_max"])
    values["diverged"] = summary.get("diverged")
    if summary.get("diverged"):
        values["diverged_at_s"] = summary.get("diverged_at_s")
        values["reason"] = summary.get("reason")
    values["error"] = summary.get("error")
    values["passed"] = summary["passed"]
    values["broken"] = "; ".join(summary["broken"])
    return {name: _cell(kind, values.get(name)) for name, kind, _ in COLUMNS}


def _text(value) -> str:
    if value is None:
        return ""
    return repr(value) if isinstance(value, float) else str(value)


def write_csv(rows: list[dict], path: Path) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow([name for name, _, _ in COLUMNS])
        w.writerows([_text(r[name]) for name, _, _ in COLUMNS] for r in rows)
    os.replace(tmp, path)


def arrow_schema():
    """The pyarrow schema of :data:`COLUMNS`, each field's description in its metadata."""
    import pyarrow as pa
    types = {FLOAT: pa.float64(), INT: pa.int64(), BOOL: pa.bool_(), STRING: pa.string()}
    return pa.schema([pa.field(name, types[kind], metadata={"description": text})
                      for name, kind, text in COLUMNS])


def write_parquet(rows: list[dict], path: Path) -> bool:
    """Write ``results.parquet``; without pyarrow, write nothing (and remove an older one, which
    would no longer match the CSV) and return False."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        path.unlink(missing_ok=True)
        return False
    schema = arrow_schema()
    table = pa.table({f.name: pa.array([r[f.name] for r in rows], f.type) for f in schema}, schema=schema)
    tmp = path.with_name(f".{path.name}.tmp")
    pq.write_table(table, tmp)
    os.replace(tmp, path)
    return True


def percentiles(rows: list[dict]) -> dict:
    """p50, p90, p95, p99 and max of each figure column over the rows that have it (the
    cases flown to the end), and how many those are: alpha and theta each over its own cases."""
    import numpy as np
    out = {}
    for name, _, _ in FIGURES:
        vals = np.array([r[name] for r in rows if r[name] is not None and r["diverged"] is False], float)
        if vals.size:
            qs = np.percentile(vals, [50, 90, 95, 99, 100])
            out[name] = {"cases": int(vals.size), **dict(zip(("p50", "p90", "p95", "p99", "max"), qs.tolist()))}
    return out
