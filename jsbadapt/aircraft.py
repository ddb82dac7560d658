"""Per-aircraft data: ``<name>/aircraft.toml`` and its identified parameter sets.

An aircraft is found by name on the search path of :mod:`jsbadapt.data_path` (``$JSBADAPT_AIRCRAFT_PATH``,
``./aircraft``, the user data directory, the package's own ``data/aircraft``); ``--aircraft`` may also be a
path to an aircraft directory.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import data_path, schemas
from .errors import InputError
from .files import read_toml
from .names import WU_NAMES

# the control derivatives whose signs [control_signs] gives (Remark 1)
CONTROL_SIGN_NAMES = ("l_delta_a", "l_delta_r", "m_delta_e", "n_delta_a", "n_delta_r")


@dataclass(frozen=True)
class Surface:
    """One control channel of the pass-through FCS: an actuator whose position, in ``units`` ("rad", or
    "norm" for a normalised surface), reaches the aerodynamics as ``gain x position`` in each of its
    ``outputs``. Limits ``lower < 0 < upper`` in its units, rates ``rate_decr``, ``rate_incr`` in its
    units per second."""

    name: str
    outputs: tuple[tuple[str, float], ...]
    units: str
    lower: float
    upper: float
    rate_decr: float
    rate_incr: float
    trim_inputs: tuple[tuple[str, float], ...]
    sign: str

    @property
    def command_property(self) -> str:
        """The property the law writes (trim deflection plus the law's u), in the surface's units."""
        return f"jsbadapt/{self.name}-cmd-{self.units}"

    @property
    def position_property(self) -> str:
        """The actuator's output: the one output itself when it has gain 1, else its own property."""
        if len(self.outputs) == 1 and self.outputs[0][1] == 1.0:
            return self.outputs[0][0]
        return f"jsbadapt/{self.name}-pos-{self.units}"


def _surface(s) -> Surface:
    """A :class:`Surface` from its schema table (deg and deg/s to rad and rad/s)."""
    rad = s.limits_norm is None
    scale = math.radians(1.0) if rad else 1.0
    lower, upper = s.limits_norm or s.limits_deg or (-s.limit_deg, s.limit_deg)
    rate = s.rate_limit_deg_s if rad else s.rate_limit_norm_s
    decr, incr = rate if isinstance(rate, list) else (rate, rate)
    return Surface(name=s.name, outputs=tuple(s.outputs or ((s.output, 1.0),)), units="rad" if rad else "norm",
                   lower=lower * scale, upper=upper * scale, rate_decr=decr * scale, rate_incr=incr * scale,
                   trim_inputs=tuple(s.trim_inputs), sign=s.sign)


# the stock runway sits at sea level: a condition trimmed lower than this above it flies over
# terrain lowered to this far below the trim (flown as its air raised that far over terrain at sea
# level: jsbadapt.passthrough.air_raised)
TERRAIN_CLEARANCE_FT = 2000.0


def terrain_below_ft(altitude_ft: float) -> float:
    """The terrain elevation (ft) a condition at ``altitude_ft`` is flown over: sea level where that
    leaves :data:`TERRAIN_CLEARANCE_FT`, else that far below it (sea-level air flown)."""
    return min(0.0, altitude_ft - TERRAIN_CLEARANCE_FT)


@dataclass(frozen=True)
class FlightConditionSpec:
    """Where to trim: Mach and altitude, and the terrain below (ft); the height above the ground
    whose MIL-F-8785C turbulence the aircraft meets (ft, ``None``: its own, the altitude less the
    terrain's elevation; :func:`jsbadapt.passthrough.air_raised`)."""

    name: str
    mach: float
    altitude_ft: float
    terrain_elevation_ft: float = 0.0
    turbulence_height_ft: float | None = None

    @property
    def turbulence_at_ft(self) -> float:
        """The height above the ground whose turbulence the aircraft meets (ft)."""
        return self.altitude_ft - self.terrain_elevation_ft if self.turbulence_height_ft is None \
            else self.turbulence_height_ft

    @property
    def air_raised_ft(self) -> float:
        """How far JSBSim's aircraft and air are raised (ft) above the condition's altitude so that
        its altitude above sea level, where JSBSim computes the turbulence, is the turbulence's height."""
        return self.turbulence_at_ft - self.altitude_ft


@dataclass(frozen=True)
class Aircraft:
    """An aircraft directory: the JSBSim model, its surfaces, its flight conditions."""

    name: str
    directory: Path
    description: str
    jsbsim_model: str
    model_dir: Path | None
    remove_channels: tuple[str, ...]
    surfaces: tuple[Surface, ...]
    derived_properties: dict     # property: a constant, or (source property, gain)
    initial_properties: dict
    flight_conditions: dict
    control_signs: dict | None = None   # Remark 1: signs, alpha_envelope_deg, margin
    command_filtered_law: dict = field(default_factory=dict)   # the constraint-aware law's gains here
    reference_condition: str | None = None
    identification: schemas.IdentificationEnvelope = field(default_factory=schemas.IdentificationEnvelope)

    @property
    def reference_fc(self) -> str:
        """The flight condition whose identified set starts the law's estimates: the file's
        ``reference_condition``, else FC1 (the paper's) if there is one, else the first."""
        if self.reference_condition:
            return self.reference_condition
        return "FC1" if "FC1" in self.flight_conditions else next(iter(self.flight_conditions), "FC1")

    @property
    def units(self) -> tuple[str, ...]:
        """Each surface's units ("rad" or "norm"), in the law's order."""
        return tuple(s.units for s in self.surfaces)

    def limits(self) -> np.ndarray:
        """(2, 3): the surfaces' lower and upper position limits, in their units."""
        return np.array([[s.lower for s in self.surfaces], [s.upper for s in self.surfaces]])

    def rate_limits(self) -> np.ndarray:
        """(2, 3): the surfaces' decreasing and increasing rate limits, in their units per second."""
        return np.array([[s.rate_decr for s in self.surfaces], [s.rate_incr for s in self.surfaces]])

    def _control_set(self, wu_reference):
        """The arguments of Remark 1's set (:func:`jsbadapt.law.control_constraints`) from the
        aircraft's known control signs, or None. Signs the reference set contradicts are refused:
        the projection would hold the estimates away from the truth."""
        if not self.control_signs:
            return None
        cs = self.control_signs
        wrong = [n for n in CONTROL_SIGN_NAMES
                 if cs.get(n) is not None and np.sign(wu_reference[WU_NAMES.index(n)]) != cs[n]]
        if wrong:
            raise InputError(f"aircraft {self.name!r}: [control_signs] {wrong[0]} = {cs[wrong[0]]:+d} but the "
                             f"identified {wrong[0]} is {wu_reference[WU_NAMES.index(wrong[0])]:+.4g}")
        lo, hi = cs["alpha_envelope_deg"]     # the schema's defaults filled in
        return cs, (math.radians(lo), math.radians(hi)), wu_reference, cs["margin"], cs["ceiling"]

    def control_constraints(self, wu_reference):
        """The projection constraints of the aircraft's known control signs, or None."""
        from .law import control_constraints
        args = self._control_set(wu_reference)
        return None if args is None else control_constraints(*args)

    def dh_ratio_floor(self, wu_reference) -> float:
        """Dh's least Hadamard ratio over :meth:`control_constraints`' set (0: none, or no floor)."""
        from .law import dh_ratio_floor
        args = self._control_set(wu_reference)
        return 0.0 if args is None else dh_ratio_floor(*args)

    def flight_condition(self, fc: str) -> FlightConditionSpec:
        try:
            return self.flight_conditions[fc]
        except KeyError:
            known = ", ".join(sorted(self.flight_conditions))
            raise InputError(f"aircraft {self.name!r} has no flight condition {fc!r} (known: {known})") from None

    def params_path(self, fc: str) -> Path:
        """The identified surrogate parameter file of a flight condition."""
        return self.directory / f"{fc}.toml"


def find_aircraft_dir(name: str) -> Path:
    candidate = Path(name)
    if (candidate / "aircraft.toml").is_file():
        return candidate.resolve()
    found = data_path.find("aircraft", name)
    if found is None:
        raise InputError(f"unknown aircraft {name!r}: no {name}/aircraft.toml in "
                         + ", ".join(str(r.path) for r in data_path.search_path("aircraft")) + " (jsbadapt list)")
    return found


def load_aircraft(name: str) -> Aircraft:
    """Read ``<name>/aircraft.toml`` found on the search path (or an aircraft directory's path)."""
    directory = find_aircraft_dir(name)
    path = directory / "aircraft.toml"
    f = schemas.validate(schemas.AircraftFile, read_toml(path, "aircraft file"), str(path))
    return Aircraft(
        name=f.name or directory.name,
        directory=directory,
        description=f.description,
        jsbsim_model=f.jsbsim_model,
        model_dir=(directory / f.jsbsim_model_dir) if f.jsbsim_model_dir else None,
        remove_channels=tuple(f.remove_channels),
        surfaces=tuple(_surface(s) for s in f.surface),
        derived_properties={k: v if isinstance(v, float) else (v, 1.0) if isinstance(v, str) else (v.source, v.gain)
                            for k, v in f.derived_properties.items()},
        initial_properties=dict(f.initial_properties),
        flight_conditions={key: FlightConditionSpec(key, v.mach, v.altitude_ft, v.terrain_elevation_ft,
                                                v.turbulence_height_ft)
                           for key, v in f.flight_condition.items()},
        control_signs=f.control_signs.model_dump() if f.control_signs else None,
        command_filtered_law=f.command_filtered_law.values(),
        reference_condition=f.reference_condition,
        identification=f.identification,
    )
