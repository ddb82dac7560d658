"""Per-aircraft data: ``<name>/aircraft.toml`` and its identified parameter sets.

An aircraft is found by name on the search path of :mod:`jsbadapt.data_path` (``$JSBADAPT_AIRCRAFT_PATH``,
``./aircraft``, the user data directory, the package's own ``data/aircraft``); ``--aircraft`` may also be a
path to an aircraft directory.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from . import data_path
from .errors import InputError, read_toml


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
        lo, hi = cs.get("alpha_envelope_deg", (-6.0, 20.0))
        return control_constraints(cs, (math.radians(lo), math.radians(hi)), wu_reference, cs.get("margin", 0.05),
                                   cs.get("ceiling", 5.0))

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


def _number(table: dict, key: str, where: str) -> float:
    if key not in table:
        raise InputError(f"{where}: missing {key!r}")
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"{where}: {key!r} must be a finite number, got {value!r}")
    return float(value)


def load_aircraft(name: str) -> Aircraft:
    """Read ``<name>/aircraft.toml`` found on the search path (or an aircraft directory's path)."""
    directory = find_aircraft_dir(name)
    path = directory / "aircraft.toml"
    data = read_toml(path, "aircraft file")
    try:
        surfaces = tuple(
            Surface(
                name=s["name"],
                output=s["output"],
                limit_rad=math.radians(_number(s, "limit_deg", str(path))),
                rate_limit_rad_s=math.radians(_number(s, "rate_limit_deg_s", str(path))),
                trim_inputs=tuple((str(p), float(g)) for p, g in s.get("trim_inputs", [])),
                sign=s.get("sign", ""),
            )
            for s in data["surface"]
        )
        if [s.name for s in surfaces] != ["aileron", "rudder", "elevator"]:
            raise InputError(f"{path}: surfaces must be aileron, rudder, elevator in that order (u = da, dr, de)")
        fcs = {
            key: FlightConditionSpec(
                name=key,
                mach=_number(v, "mach", f"{path} [flight_condition.{key}]"),
                altitude_ft=_number(v, "altitude_ft", f"{path} [flight_condition.{key}]"),
                terrain_elevation_ft=float(v.get("terrain_elevation_ft", 0.0)),
            )
            for key, v in data.get("flight_condition", {}).items()
        }
        model_dir = data.get("jsbsim_model_dir")
        return Aircraft(
            name=data.get("name", directory.name),
            directory=directory,
            description=data.get("description", ""),
            jsbsim_model=data["jsbsim_model"],
            model_dir=(directory / model_dir) if model_dir else None,
            remove_channels=tuple(data.get("remove_channels", [])),
            surfaces=surfaces,
            derived_properties=dict(data.get("derived_properties", {})),
            initial_properties=dict(data.get("initial_properties", {})),
            flight_conditions=fcs,
            control_signs=dict(data["control_signs"]) if "control_signs" in data else None,
            command_filtered_law=dict(data.get("command_filtered_law", {})),
        )
    except KeyError as exc:
        raise InputError(f"{path}: missing {exc.args[0]!r}") from None
