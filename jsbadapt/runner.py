"""Fly a case: :func:`fly` (one case, its record and summary) and :func:`fly_surrogate_batch` (many
surrogate cases in one compiled program).

The layout of a flight: :mod:`jsbadapt.case` (the case and its assembly), :mod:`jsbadapt.loop`
(the loop), :mod:`jsbadapt.kernels` (its compiled steps), :mod:`jsbadapt.vectorised` (the batch
kernel), :mod:`jsbadapt.record` (the record and the run directory), :mod:`jsbadapt.metrics` (the
summary).
"""

from __future__ import annotations

import numpy as np

from . import metrics
from .case import Case, Prepared, make_plant, prepare, sensor_options
from .loop import Flight, RunOptions
from .outputs import output_set
from .record import RunResult
from .vectorised import simulate_surrogate_batch


def start(case: Case, prepared: Prepared | None = None) -> tuple[Flight, Prepared]:
    """A case's :class:`~jsbadapt.loop.Flight`, ready for its first step, and the prepared case
    (``prepared``: :func:`prepare`'s of this case, when the caller has it already)."""
    p = prepared or prepare(case)
    plant = make_plant(case, p.aircraft, p.fc, p.truth)
    return Flight(plant, p.maneuver, RunOptions(xi0=p.xi0, law=p.law, rate_hz=case.rate_hz,
                                                w_true=None if p.truth is None else p.truth.w,
                                                sampled=case.sampled, **sensor_options(case))), p


def summary(case: Case, prepared: Prepared, flight: Flight) -> tuple[RunResult, dict]:
    """What a flight of ``case`` has flown so far and its ``summary.json``."""
    plant, result = flight.plant, flight.result()
    result.surface_units = tuple(prepared.aircraft.units)
    extra = dict(prepared.extra, trim_u_deg=np.degrees(plant.trim_u).tolist())
    if case.plant == "jsbsim":
        extra["autothrottle"] = case.autothrottle
        extra["turbulence"] = case.turbulence
        extra["turbulence_seed"] = case.turbulence_seed if case.turbulence else None
        extra["turbulence_height_ft"] = plant.fc.turbulence_at_ft if case.turbulence else None
        extra["wind_ned_fps"] = list(case.wind_ned_fps)
        extra["fdm_rate_hz"] = plant.fdm_rate_hz
        extra["gust"] = None if plant.gust is None else {
            "magnitude_fps": plant.gust.magnitude_fps, "direction_ned": plant.gust.direction_ned.tolist(),
            "start_s": plant.gust.start_s, "durations_s": [plant.gust.rise_s, plant.gust.steady_s, plant.gust.fall_s]}
    if getattr(plant, "limits_rad", None) is not None:
        extra["saturation"] = metrics.saturation(result.surfaces, result.dt_s, plant.limits_rad,
                                                 plant.rate_limits_rad_s)
    return result, metrics.summary(result, **extra)


def fly(case: Case, prepared: Prepared | None = None) -> tuple[RunResult, dict]:
    """Fly a case to its end: its recorded result and its ``summary.json``."""
    flight, p = start(case, prepared)
    flight.run()
    return summary(case, p, flight)


def batchable(case: Case) -> bool:
    """Whether :func:`fly_surrogate_batch` flies this case as :func:`fly` would (the continuous
    surrogate, no sensor)."""
    return (case.plant == "surrogate" and not case.sampled and not case.surface_limits
            and case.sensor_noise_deg is None and not case.sensor_delay_s)


def fly_surrogate_batch(cases: list[Case]) -> list[dict]:
    """The summaries :func:`fly` would write for these surrogate cases (:func:`batchable`), the
    cases that share a maneuver, a rate and a law flown together in one compiled program."""
    preps = [prepare(c) for c in cases]
    groups: dict = {}
    for i, p in enumerate(preps):
        m = p.maneuver
        key = (m.name, m.outputs, m.duration_s, m.segments, m.command_poles, p.case.rate_hz, p.law.gains.tobytes(),
               len(p.xi0))
        groups.setdefault(key, []).append(i)
    summaries: list = [None] * len(cases)
    for key, idx in groups.items():
        ps = [preps[i] for i in idx]
        maneuver, rate_hz = ps[0].maneuver, key[5]
        b = simulate_surrogate_batch([p.truth for p in ps], maneuver, np.array([p.xi0 for p in ps]), ps[0].law,
                                     rate_hz)
        labels = output_set(maneuver.outputs).labels
        for j, (i, p) in enumerate(zip(idx, ps)):
            flown = b["samples"][j] > 0
            summaries[i] = metrics.figures(
                "surrogate", maneuver.name, labels,
                b["e_max_deg"][j] if flown else None, b["u_max_deg"][j] if flown else None,
                b["p_max_deg_s"][j] if flown else None, b["final_error_deg"][j] if flown else None,
                b["diverged"][j], float(b["diverged_at_s"][j]) if b["diverged"][j] else None, b["reason"][j],
                float(b["sim_time_s"][j]), 1.0 / rate_hz, **p.extra,
                trim_u_deg=np.degrees(np.radians(p.truth.trim_u_deg)).tolist())     # as the plant's, to the bit
    return summaries
