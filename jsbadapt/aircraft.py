"""Per-aircraft data: ``<name>/aircraft.toml`` and its identified parameter sets.

An aircraft is found by name on the search path of :mod:`jsbadapt.data_path` (``$JSBADAPT_AIRCRAFT_PATH``,
``./aircraft``, the user data directory, the package's own ``data/aircraft``); ``--aircraft`` may also be a
path to an aircraft directory.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from . import data_path, schemas
from .errors import InputError
from .files import read_toml


@dataclass(frozen=True)
class Surface:
    """One control surface of the pass-through FCS; angles in rad, rates in rad/s."""

    name: str
    output: str
    limit_rad: float
    rate_limit_rad_s: float
    trim_inputs: tuple[tuple[str, float], ...]
    sign: str

    @property
    def command_property(self) -> str:
        """The property the law writes, in rad (trim deflection plus the law's u)."""
        return f"jsbadapt/{self.name}-cmd-rad"


@dataclass(frozen=True)
class FlightConditionSpec:
    """Where to trim: Mach and altitude, and the terrain below (ft)."""

    name: str
    mach: float
    altitude_ft: float
    terrain_elevation_ft: float = 0.0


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
    derived_properties: dict
    initial_properties: dict
    flight_conditions: dict
    control_signs: dict | None = None   # Remark 1: signs, alpha_envelope_deg, margin
    command_filtered_law: dict = field(default_factory=dict)   # the constraint-aware law's gains here

    def control_constraints(self, wu_reference):
        """The projection constraints of the aircraft's known control signs, or None."""
        from .law import control_constraints
        if not self.control_signs:
            return None
        cs = self.control_signs
        lo, hi = cs["alpha_envelope_deg"]     # the schema's defaults filled in
        return control_constraints(cs, (math.radians(lo), math.radians(hi)), wu_reference, cs["margin"], cs["ceiling"])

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
        surfaces=tuple(Surface(name=s.name, output=s.output, limit_rad=math.radians(s.limit_deg),
                               rate_limit_rad_s=math.radians(s.rate_limit_deg_s), trim_inputs=tuple(s.trim_inputs),
                               sign=s.sign) for s in f.surface),
        derived_properties=dict(f.derived_properties),
        initial_properties=dict(f.initial_properties),
        flight_conditions={key: FlightConditionSpec(key, v.mach, v.altitude_ft, v.terrain_elevation_ft)
                           for key, v in f.flight_condition.items()},
        control_signs=f.control_signs.model_dump() if f.control_signs else None,
        command_filtered_law=f.command_filtered_law.values(),
    )
