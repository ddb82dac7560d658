"""Surrogate parameter sets: the coefficients of the Eq. 28 model at one flight condition.

Names follow ``controller.md``; units 1/s, 1/s^2, per rad. A set is read from and written to the
TOML file of the contract (``[flight_condition]``, ``[inertia]``, ``[w1]``, ``[wp]``, ``[wq]``,
``[wr]``, ``[wu]``, ``[plant_only]``; optional ``[trim]`` and ``[identification]``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import NamedTuple

import numpy as np
import tomli_w
from numba import njit

from .errors import InputError, read_toml

W1_NAMES = ("z_alpha", "y_beta")
WP_NAMES = ("l_beta", "l_p", "l_q", "l_r", "l_beta_alpha", "l_r_alpha")
WQ_NAMES = ("m_alpha", "m_q", "m_alpha_dot")
WR_NAMES = ("n_beta", "n_r", "n_p", "n_p_alpha", "n_q")
W2_NAMES = WP_NAMES + WQ_NAMES + WR_NAMES
WU_NAMES = ("l_delta_a", "l_alpha_delta_a", "l_delta_r", "m_delta_e", "n_delta_a", "n_alpha_delta_a", "n_delta_r")
PLANT_ONLY_NAMES = ("y_delta_a", "y_delta_r", "z_delta_e")
INERTIA_NAMES = ("i1", "i2", "i3")
FC_NUMBERS = ("mach", "altitude_ft", "V_fps", "alpha0_deg", "theta0_deg", "g0_fps2")
TRIM_NUMBERS = ("da0_deg", "dr0_deg", "de0_deg", "throttle")

_TABLES = {"w1": W1_NAMES, "wp": WP_NAMES, "wq": WQ_NAMES, "wr": WR_NAMES, "wu": WU_NAMES,
           "plant_only": PLANT_ONLY_NAMES, "inertia": INERTIA_NAMES}
_OPTIONAL = {"trim", "identification"}


class Known(NamedTuple):
    """What the law knows of the aircraft: inertia ratios, trim, g0/V (1/s), and the trim's
    trigonometry (so the inner loops need not recompute it). Build it with :func:`known`."""

    i1: float
    i2: float
    i3: float
    alpha0: float
    theta0: float
    g0_V: float
    sin_alpha0: float
    cos_alpha0: float
    cos_theta0: float


@njit(cache=True)
def known(i1, i2, i3, alpha0, theta0, g0_V):
    """A :class:`Known` with its trigonometry filled in."""
    return Known(i1, i2, i3, alpha0, theta0, g0_V, math.sin(alpha0), math.cos(alpha0), math.cos(theta0))


@dataclass(frozen=True)
class FlightCondition:
    name: str
    mach: float
    altitude_ft: float
    V_fps: float
    alpha0_deg: float
    theta0_deg: float
    g0_fps2: float = 32.174


@dataclass(frozen=True)
class ParameterSet:
    """The Eq. 28 coefficients at one flight condition.

    Vectors are numpy arrays in the order of the ``*_NAMES`` tuples of this module:
    ``w1`` (2,), ``w2`` (14,) = (wp, wq, wr), ``wu`` (7,), ``plant_only`` (3,).
    ``trim_u_deg`` is the surface deflection at trim (da, dr, de): the model's ``u`` is
    the deflection from it.
    """

    fc: FlightCondition
    inertia: np.ndarray
    w1: np.ndarray
    w2: np.ndarray
    wu: np.ndarray
    plant_only: np.ndarray
    trim_u_deg: np.ndarray = field(default_factory=lambda: np.zeros(3))
    throttle: float = float("nan")
    identification: dict = field(default_factory=dict)

    @property
    def known(self) -> Known:
        fc = self.fc
        return known(*map(float, self.inertia), math.radians(fc.alpha0_deg), math.radians(fc.theta0_deg),
                     fc.g0_fps2 / fc.V_fps)

    @property
    def w(self) -> np.ndarray:
        """All 23 unknowns (w1, w2, wu)."""
        return np.concatenate([self.w1, self.w2, self.wu])

    def design_model(self) -> "ParameterSet":
        """The same set with the plant-only control forces removed (the law's exact model)."""
        return replace(self, plant_only=np.zeros(3))

    def value(self, name: str) -> float:
        for names, vec in ((W1_NAMES, self.w1), (W2_NAMES, self.w2), (WU_NAMES, self.wu),
                           (PLANT_ONLY_NAMES, self.plant_only), (INERTIA_NAMES, self.inertia)):
            if name in names:
                return float(vec[names.index(name)])
        raise KeyError(name)

    def to_dict(self) -> dict:
        fc = self.fc
        d = {"flight_condition": {"name": fc.name, **{k: float(getattr(fc, k)) for k in FC_NUMBERS}}}
        for table, names in (("inertia", INERTIA_NAMES), ("w1", W1_NAMES), ("wp", WP_NAMES),
                             ("wq", WQ_NAMES), ("wr", WR_NAMES), ("wu", WU_NAMES), ("plant_only", PLANT_ONLY_NAMES)):
            d[table] = {n: self.value(n) for n in names}
        d["trim"] = {"da0_deg": float(self.trim_u_deg[0]), "dr0_deg": float(self.trim_u_deg[1]),
                     "de0_deg": float(self.trim_u_deg[2])}
        if math.isfinite(self.throttle):
            d["trim"]["throttle"] = float(self.throttle)
        if self.identification:
            d["identification"] = self.identification
        return d


def _finite(value, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{where} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise InputError(f"{where} must be finite, got {value!r}")
    return float(value)


def _table(data: dict, table: str, names: tuple, where: str, required: bool = True) -> dict:
    t = data.get(table)
    if t is None:
        if required:
            raise InputError(f"{where}: missing table [{table}]")
        return {}
    if not isinstance(t, dict):
        raise InputError(f"{where}: [{table}] must be a table")
    unknown = [k for k in t if k not in names]
    if unknown:
        raise InputError(f"{where}: unknown parameter {unknown[0]!r} in [{table}] (known: {', '.join(names)})")
    if required:
        missing = [n for n in names if n not in t]
        if missing:
            raise InputError(f"{where}: missing parameter {missing[0]!r} in [{table}]")
    return {k: _finite(v, f"{where}: [{table}] {k}") for k, v in t.items()}


def from_dict(data: dict, where: str = "parameter set") -> ParameterSet:
    """Validate a parsed parameter file; every problem is an :class:`InputError`."""
    allowed = set(_TABLES) | _OPTIONAL | {"flight_condition"}
    unknown = [k for k in data if k not in allowed]
    if unknown:
        raise InputError(f"{where}: unknown table [{unknown[0]}]")
    fct = data.get("flight_condition")
    if not isinstance(fct, dict):
        raise InputError(f"{where}: missing table [flight_condition]")
    bad = [k for k in fct if k not in FC_NUMBERS and k != "name"]
    if bad:
        raise InputError(f"{where}: unknown key {bad[0]!r} in [flight_condition]")
    nums = {}
    for k in FC_NUMBERS:
        if k == "g0_fps2" and k not in fct:
            continue
        if k not in fct:
            raise InputError(f"{where}: missing {k!r} in [flight_condition]")
        nums[k] = _finite(fct[k], f"{where}: [flight_condition] {k}")
    if nums["V_fps"] <= 0:
        raise InputError(f"{where}: [flight_condition] V_fps must be positive, got {nums['V_fps']}")
    fc = FlightCondition(name=str(fct.get("name", "")), **nums)
    t = {name: _table(data, name, names, where) for name, names in _TABLES.items()}
    trim = _table(data, "trim", TRIM_NUMBERS, where, required=False)
    return ParameterSet(
        fc=fc,
        inertia=np.array([t["inertia"][n] for n in INERTIA_NAMES]),
        w1=np.array([t["w1"][n] for n in W1_NAMES]),
        w2=np.array([t[tab][n] for tab, names in (("wp", WP_NAMES), ("wq", WQ_NAMES), ("wr", WR_NAMES))
                     for n in names]),
        wu=np.array([t["wu"][n] for n in WU_NAMES]),
        plant_only=np.array([t["plant_only"][n] for n in PLANT_ONLY_NAMES]),
        trim_u_deg=np.array([trim.get(k, 0.0) for k in TRIM_NUMBERS[:3]]),
        throttle=trim.get("throttle", float("nan")),
        identification=dict(data.get("identification", {})),
    )


def load(path: str | Path) -> ParameterSet:
    data = read_toml(path, "parameter file")
    return from_dict(data, str(path))


def save(params: ParameterSet, path: str | Path, header: str = "") -> None:
    text = "".join(f"# {line}\n" for line in header.splitlines()) + tomli_w.dumps(params.to_dict())
    Path(path).write_text(text)
