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

A maneuver is named by a file's path or by its name on the search path of :mod:`jsbadapt.data_path`
(``./maneuvers``, the user data directory, the package's own ``data/maneuvers``: the built-in ones).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from . import data_path
from .command import PAPER_POLES, coefficients
from .errors import InputError, read_toml
from .outputs import OUTPUT_SETS

_KEYS = {"name", "description", "outputs", "duration_s", "fc", "command_poles", "segment", "reference"}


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
    unknown = [k for k in data if k not in _KEYS]
    if unknown:
        raise InputError(f"{where}: unknown key {unknown[0]!r} (known: {', '.join(sorted(_KEYS))})")
    for key in ("outputs", "duration_s", "segment"):
        if key not in data:
            raise InputError(f"{where}: missing {key!r}")
    outputs = data["outputs"]
    if outputs not in OUTPUT_SETS:
        raise InputError(f"{where}: unknown output set {outputs!r} (known: {', '.join(OUTPUT_SETS)})")
    duration = _check_duration(data["duration_s"], where)
    segs = data["segment"]
    if not isinstance(segs, list) or not segs:
        raise InputError(f"{where}: needs at least one [[segment]]")
    segments = []
    for i, seg in enumerate(segs):
        w = f"{where}: segment {i + 1}"
        if not isinstance(seg, dict) or set(seg) - {"start_s", "target_deg"} or "target_deg" not in seg:
            raise InputError(f"{w}: a segment has start_s and target_deg (3 values) only")
        start = seg.get("start_s", 0.0)
        if isinstance(start, bool) or not isinstance(start, (int, float)) or not math.isfinite(start) or start < 0:
            raise InputError(f"{w}: start_s must be a finite number >= 0, got {start!r}")
        tg = seg["target_deg"]
        if not isinstance(tg, list) or len(tg) != 3:
            raise InputError(f"{w}: target_deg needs 3 values")
        for t in tg:
            if t != "trim" and (isinstance(t, bool) or not isinstance(t, (int, float)) or not math.isfinite(t)):
                raise InputError(f"{w}: a target is a finite number of degrees or \"trim\", got {t!r}")
        segments.append((float(start), tuple(t if t == "trim" else float(t) for t in tg)))
    if segments[0][0] != 0.0:
        raise InputError(f"{where}: the first segment must start at 0 s")
    if any(b[0] <= a[0] for a, b in zip(segments, segments[1:])):
        raise InputError(f"{where}: segment start times must increase")
    poles = PAPER_POLES
    if "command_poles" in data:
        raw = data["command_poles"]
        try:
            poles = tuple(complex(float(re), float(im)) for re, im in raw)
        except (TypeError, ValueError):
            raise InputError(f"{where}: command_poles is a list of 3 [real, imag] pairs") from None
        coefficients(poles)
    fc = data.get("fc")
    if fc is not None and not isinstance(fc, str):
        raise InputError(f"{where}: fc must be a flight condition name")
    reference = data.get("reference", {})
    if not isinstance(reference, dict):
        raise InputError(f"{where}: [reference] must be a table")
    return Maneuver(str(data.get("name", Path(where).stem)), outputs, duration, tuple(segments), poles, fc,
                    str(data.get("description", "")), reference)


def load(name_or_path: str) -> Maneuver:
    """A maneuver file by path, or a maneuver by name on the search path."""
    path = Path(name_or_path)
    if not path.suffix == ".toml" or not path.exists():
        found = data_path.find("maneuvers", name_or_path)
        if found is not None:
            path = found
        elif path.suffix != ".toml":
            raise InputError(f"unknown maneuver {name_or_path!r} (found: {', '.join(data_path.names('maneuvers'))}; "
                             "jsbadapt list shows where; or give a .toml file)")
    data = read_toml(path, "maneuver file")
    return from_dict(data, str(path))
