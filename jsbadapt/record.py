"""The record of a run: one row a loop step, its named columns, :class:`RunResult` and its files.

The loop kernels write the record (a float array, one row a step, the columns :data:`COLUMNS`,
then a plant's own channels: the values its reading has beyond :data:`READ_WIDTH`);
:class:`RunResult` holds it as named arrays; :func:`write_run` writes a run directory.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .files import json_text
from .law import XI_SIZE
from .maneuvers import Maneuver
from .outputs import OutputSet
from .params import W1_NAMES, W2_NAMES, WU_NAMES, Known

STATE_NAMES = ("p", "q", "r", "alpha", "beta", "phi", "theta")
STATE_UNITS = ("deg_s", "deg_s", "deg_s", "deg", "deg", "deg", "deg")
ESTIMATE_NAMES = W1_NAMES + W2_NAMES + WU_NAMES

# the record's columns and their widths: time (s), state x (rad, rad/s), command yc (rad), error
# e (rad), the law's u (rad from trim), the surfaces' positions (rad, absolute), the paper's law
# state xi, s, omega_t (rad/s), V (ft/s) and U2 (the Lyapunov function, where the truth is known)
COLUMNS = (("t", 1), ("x", 7), ("yc", 3), ("e", 3), ("u", 3), ("surfaces", 3), ("xi", XI_SIZE), ("s", 3),
           ("omega_t", 3), ("V_fps", 1), ("U2", 1))
SLICES: dict = {}
_start = 0
for _name, _n in COLUMNS:
    SLICES[_name] = slice(_start, _start + _n)
    _start += _n
RECORD_WIDTH = _start
# where the kernels write (first column of each)
REC_T, REC_X, REC_YC, REC_E, REC_U, REC_SURFACES, REC_XI, REC_S, REC_OMEGA_T, REC_V, REC_U2 = (
    SLICES[n].start for n, _ in COLUMNS)
RUN_FILES = ("summary.json", "timeseries.csv")      # what write_run writes
# a sampled plant's reading (a tuple of floats, one read of the plant a step): the record's measured
# columns, the state x (7), the surfaces' positions (3) and V (ft/s), the height above the ground
# (ft; 0 once any contact point touches it, inf where the plant has no ground), then the plant's own channels
READ_X, READ_SURFACES, READ_V, READ_AGL = 0, 7, 10, 11
READ_WIDTH = 12
SURFACE_NAMES = ("da", "dr", "de")


def surface_columns(units=("rad", "rad", "rad")) -> tuple[list[str], list[str]]:
    """The names of the law's u and of the surfaces' positions in the record by name: a surface in
    radians is written in degrees (``da_deg``, ``da_pos_deg``), a normalised one in its own units
    (``da_norm``, ``da_pos_norm``); ``units`` (3,): "rad" or "norm", aileron, rudder, elevator."""
    label = ["deg" if u == "rad" else "norm" for u in units]
    return ([f"{n}_{l}" for n, l in zip(SURFACE_NAMES, label)],
            [f"{n}_pos_{l}" for n, l in zip(SURFACE_NAMES, label)])


def in_surface_units(values: np.ndarray, units=("rad", "rad", "rad")) -> np.ndarray:
    """(n, 3) surface values as the law holds them (rad, or normalised) to what :func:`surface_columns`
    names them: degrees for a surface in radians, unchanged for a normalised one."""
    scale = np.array([np.degrees(1.0) if u == "rad" else 1.0 for u in units])
    return np.asarray(values) * scale


@dataclass
class RunResult:
    """Every loop step of a run: arrays with a leading time axis (n,)."""

    plant: str
    maneuver: Maneuver
    outputs: OutputSet
    t: np.ndarray
    x: np.ndarray          # (n, 7) rad, rad/s
    yc: np.ndarray         # (n, 3) rad
    e: np.ndarray          # (n, 3) rad
    u: np.ndarray          # (n, 3) rad (normalised surfaces: their units), the law's u
    surfaces: np.ndarray   # (n, 3) rad (or normalised), the deflections the plant applied
    xi: np.ndarray         # (n, 26) the paper's law state (xs, w1h, w2h, wuh)
    s: np.ndarray          # (n, 3) the law's surface variable s = e + K0 xs
    omega_t: np.ndarray    # (n, 3) rad/s, omega - omega_d
    V_fps: np.ndarray      # (n,)
    U2: np.ndarray | None
    diverged: bool = False
    reason: str = ""
    diverged_at_s: float | None = None
    wall_time_s: float = 0.0
    loop_wall_s: float = 0.0   # the stepping alone, without loading and trimming the plant
    dt_s: float = 0.001
    plant_known: Known | None = None   # the law's constants at trim
    flight: dict | None = None         # JSBSim: its flight channels by name (jsbsim_plant.FLIGHT_CHANNELS), (n,) each
    surface_units: tuple = ("rad", "rad", "rad")   # aileron, rudder, elevator: "rad" or "norm"

    def columns(self) -> dict:
        """The record by name, units in the names (deg, deg_s, fps, norm, ...): t, the state, V,
        commands, errors, the law's u and the surfaces' positions (:func:`surface_columns`), the
        estimates (``*_hat``), U2 when known, and JSBSim's flight channels (position, heading, Mach,
        load factor); (n,) each."""
        labels = self.outputs.labels
        commanded, positions = surface_columns(self.surface_units)
        header = (["t"] + [f"{n}_{u}" for n, u in zip(STATE_NAMES, STATE_UNITS)] + ["V_fps"]
                  + [f"{n}_c_deg" for n in labels] + [f"e_{n}_deg" for n in labels] + commanded + positions
                  + [f"{n}_hat" for n in ESTIMATE_NAMES] + (["U2"] if self.U2 is not None else []))
        cols = [self.t[:, None], np.degrees(self.x), self.V_fps[:, None], np.degrees(self.yc),
                np.degrees(self.e), in_surface_units(self.u, self.surface_units),
                in_surface_units(self.surfaces, self.surface_units), self.xi[:, 3:]]
        if self.U2 is not None:
            cols.append(self.U2[:, None])
        if self.flight is not None:
            header += list(self.flight)
            cols += [v[:, None] for v in self.flight.values()]
        table = np.hstack(cols)
        return {name: table[:, i] for i, name in enumerate(header)}

    def write_timeseries(self, path: Path, every: int = 1) -> None:
        """``timeseries.csv``: :meth:`columns`, one row every ``every`` steps (and the last)."""
        columns = self.columns()
        table = np.column_stack(list(columns.values()))
        idx = np.arange(0, len(self.t), max(1, every))
        if len(self.t) and idx[-1] != len(self.t) - 1:
            idx = np.append(idx, len(self.t) - 1)
        with open(path, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(list(columns))
            for row in table[idx]:
                w.writerow([f"{v:.10g}" for v in row])

    @classmethod
    def from_record(cls, record: np.ndarray, n: int, with_U2: bool, channels: tuple = (), **fields) -> "RunResult":
        """The result of the first ``n`` rows of ``record`` (U2 where ``with_U2``), the plant's
        ``channels`` (names) its columns after :data:`RECORD_WIDTH`, the result's ``flight``."""
        arrays = {name: record[:n, sl] for name, sl in SLICES.items()}
        for name in ("t", "V_fps", "U2"):
            arrays[name] = arrays[name][:, 0]
        if not with_U2:
            arrays["U2"] = None
        if channels:
            fields["flight"] = {name: record[:n, RECORD_WIDTH + i].copy() for i, name in enumerate(channels)}
        return cls(**arrays, **fields)


def write_run(out: Path, result: RunResult, summary: dict, record_hz: float = 100.0) -> None:
    """``summary.json`` and ``timeseries.csv`` (every step of a ``record_hz`` grid) into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.json").write_text(json_text(summary, indent=2))
    result.write_timeseries(out / "timeseries.csv", every=max(1, int(round(1.0 / (result.dt_s * record_hz)))))
