"""Maneuvers: target schedules ``ystar(t)`` for the command generator, read from TOML.

A maneuver file (the contract of ``architecture.md``)::

    name = "roll-and-pull"
    outputs = "phi-alpha-beta"        # or "phi-theta-beta"
    duration_s = 10.0
    fc = "FC1"                        # optional: the flight condition it is meant for
    command_poles = [[-0.8, 0.0], [-0.8, 0.565], [-0.8, -0.565]]   # optional, [real, imag]
    [[segment]]
    start_s = 0.0
    target_deg = [360.0, 10.0, 0.0]
    [[segment]]
    start_s = 5.0
    target_deg = [0.0, "trim", 0.0]   # "trim": the output's value at the trim point
    [reference]                       # optional: published figures shown beside a run's
    e_max_deg = [0.26, 0.11, 0.013]

A maneuver is named by a file's path or by its name: first in the flown aircraft's own
``maneuvers/`` folder (where ``jsbadapt onboard`` writes its ``fig1-FC1`` and the rest), then on the
search path of :mod:`jsbadapt.data_path` (``./maneuvers``, the user data directory, the package's own
``data/maneuvers``: the built-in ones).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from . import data_path, schemas
from .command import PAPER_POLES, coefficients
from .errors import InputError
from .files import read_toml

@dataclass(frozen=True)
class Maneuver:
    name: str
    outputs: str
    duration_s: float
    segments: tuple[tuple[float, tuple], ...]   # (start_s, targets in deg or "trim")
    command_poles: tuple[complex, complex, complex] = PAPER_POLES
    fc: str | None = None
    description: str = ""
    reference: dict = field(default_factory=dict)   # published figures: e_max_deg, u_max_deg, ...

    def with_duration(self, duration_s: float) -> "Maneuver":
        return replace(self, duration_s=_check_duration(duration_s, "--duration"))

    def schedule(self, trim_y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Switch times (n,) s and targets ``ystar`` (n, 3) rad, ``"trim"`` resolved to ``trim_y``."""
        starts = np.array([s for s, _ in self.segments])
        targets = np.array([[trim_y[i] if t == "trim" else math.radians(t) for i, t in enumerate(tg)]
                            for _, tg in self.segments])
        return starts, targets

    @property
    def command_coefficients(self) -> np.ndarray:
        return coefficients(self.command_poles)


def _check_duration(d, where: str) -> float:
    if isinstance(d, bool) or not isinstance(d, (int, float)) or not math.isfinite(d) or d <= 0:
        raise InputError(f"{where}: duration must be a positive finite number of seconds, got {d!r}")
    return float(d)


def from_dict(data: dict, where: str) -> Maneuver:
    """A maneuver from a parsed file (:class:`jsbadapt.schemas.ManeuverFile`); every problem an InputError."""
    m = schemas.validate(schemas.ManeuverFile, data, where)
    poles = PAPER_POLES
    if m.command_poles is not None:
        poles = tuple(complex(re, im) for re, im in m.command_poles)
        try:
            coefficients(poles)
        except InputError as exc:
            raise InputError(f"{where}: {exc}") from None
    segments = tuple((s.start_s, tuple(s.target_deg)) for s in m.segment)
    return Maneuver(m.name or Path(where).stem, m.outputs, m.duration_s, segments, poles, m.fc, m.description,
                    m.reference.model_dump(exclude_defaults=True))


def aircraft_maneuver_dir(aircraft_dir: str | Path) -> Path:
    """The folder of an aircraft's own maneuvers, its ``maneuvers/`` (``jsbadapt onboard`` writes
    there; it need not exist)."""
    return Path(aircraft_dir) / "maneuvers"


def aircraft_maneuvers(aircraft_dir: str | Path) -> dict[str, Path]:
    """An aircraft folder's own maneuver files by name (the ``*.toml`` in
    :func:`aircraft_maneuver_dir`), in name order; ``{}`` without any."""
    return {f.stem: f for f in sorted(aircraft_maneuver_dir(aircraft_dir).glob("*.toml"))}


def resolve(name_or_path: str, aircraft_dir: Path | None = None) -> Path:
    """The file a maneuver file's path or a maneuver's name means: by name, in ``aircraft_dir``'s
    ``maneuvers/`` folder (the flown aircraft's own, :func:`aircraft_maneuvers`), then on the
    search path; an :class:`InputError` for an unknown name."""
    path = Path(name_or_path)
    if not path.suffix == ".toml" or not path.exists():
        own = {} if aircraft_dir is None else aircraft_maneuvers(aircraft_dir)
        found = own.get(name_or_path) or data_path.find("maneuvers", name_or_path)
        if found is not None:
            path = found
        elif path.suffix != ".toml":
            where = f"{aircraft_maneuver_dir(aircraft_dir)}: {', '.join(own)}; " if own else ""
            raise InputError(f"unknown maneuver {name_or_path!r} (found: {where}{', '.join(data_path.names('maneuvers'))}; "
                             "jsbadapt list shows where; or give a .toml file)")
    return path


def load(name_or_path: str, aircraft_dir: Path | None = None) -> Maneuver:
    """A maneuver file by path, or a maneuver by name (:func:`resolve`)."""
    path = resolve(name_or_path, aircraft_dir)
    return from_dict(read_toml(path, "maneuver file"), str(path))
