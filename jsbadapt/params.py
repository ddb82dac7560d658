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

from . import schemas
from .files import read_toml
from .names import FC_NUMBERS, INERTIA_NAMES, PLANT_ONLY_NAMES, W1_NAMES, W2_NAMES, WP_NAMES, WQ_NAMES, WR_NAMES, WU_NAMES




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


def from_dict(data: dict, where: str = "parameter set") -> ParameterSet:
    """A parameter set from a parsed file (:class:`jsbadapt.schemas.ParameterFile`); every problem an InputError."""
    f = schemas.validate(schemas.ParameterFile, data, where)
    fct = f.flight_condition
    return ParameterSet(
        fc=FlightCondition(name=fct.name, **{k: getattr(fct, k) for k in FC_NUMBERS}),
        inertia=np.array([getattr(f.inertia, n) for n in INERTIA_NAMES]),
        w1=np.array([getattr(f.w1, n) for n in W1_NAMES]),
        w2=np.array([getattr(table, n) for table, names in ((f.wp, WP_NAMES), (f.wq, WQ_NAMES), (f.wr, WR_NAMES))
                     for n in names]),
        wu=np.array([getattr(f.wu, n) for n in WU_NAMES]),
        plant_only=np.array([getattr(f.plant_only, n) for n in PLANT_ONLY_NAMES]),
        trim_u_deg=np.array([f.trim.da0_deg, f.trim.dr0_deg, f.trim.de0_deg]),
        throttle=float("nan") if f.trim.throttle is None else f.trim.throttle,
        identification=dict(f.identification),
    )


def load(path: str | Path) -> ParameterSet:
    data = read_toml(path, "parameter file")
    return from_dict(data, str(path))


def save(params: ParameterSet, path: str | Path, header: str = "") -> None:
    text = "".join(f"# {line}\n" for line in header.splitlines()) + tomli_w.dumps(params.to_dict())
    Path(path).write_text(text)
