"""Runs as Tacview flight recordings: the ACMI 2.2 text format (tacview.net/documentation/acmi).

A file is UTF-8 text: the header ``FileType=text/acmi/tacview`` and ``FileVersion=2.2``; lines of
the global object ``0`` (``ReferenceTime``, ``Title``, ``DataSource``); then one frame a record
sample, ``#<t>`` (s after ``ReferenceTime``) followed by the aircraft's line
``1,T=lon|lat|alt|roll|pitch|yaw,...`` (deg, deg, m above sea level, deg, deg, deg) and its
properties: ``AOA`` and ``AOS`` (deg), ``TAS`` (m/s), ``Mach`` and ``VerticalGForce`` (g, JSBSim
runs), and the surfaces' positions over their limits (-1 to 1): ``Elevator``, ``Rudder``,
``AileronLeft`` and ``AileronRight`` (the pair moves opposite ways: +da is the left aileron's
sign). The surrogate has no position: its track is dead-reckoned from the recorded speed,
attitude and flow angles (:func:`dead_reckoned`), over the flight condition's altitude at 0 N 0 E.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from . import __version__
from .errors import InputError

REFERENCE_TIME = "2000-01-01T00:00:00Z"     # fixed: the same run writes the same file
AIRCRAFT_ID = "1"
RUN_FILE = "flight.acmi"       # the recording compare and campaigns write into a run's folder
FT_M = 0.3048
# WGS-84 at the equator, where the tracks start: the radii of curvature north (meridian) and east
WGS84_A_FT = 20_925_646.3
WGS84_E2 = 6.69437999014e-3


def dead_reckoned(t: np.ndarray, x: np.ndarray, V_fps: np.ndarray, h0_ft: float) -> dict:
    """Position and heading integrated (trapezoidal rule) from the state ``x`` (n, 7: rad, rad/s)
    and the airspeed ``V_fps`` (n,) at times ``t`` (n,) s, in still air from 0 N 0 E at ``h0_ft``
    heading north: ``lat_deg``, ``lon_deg``, ``h_ft``, ``psi_deg`` (n,) each. The Earth's radii are
    taken at the start (a flight of minutes moves them by parts in a million)."""
    p, q, r, alpha, beta, phi, theta = x.T
    sp, cp, st, ct = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
    psi = _integral(t, (q * sp + r * cp) / ct)
    ss, cs = np.sin(psi), np.cos(psi)
    u, v, w = V_fps * np.cos(alpha) * np.cos(beta), V_fps * np.sin(beta), V_fps * np.sin(alpha) * np.cos(beta)
    north = u * ct * cs + v * (sp * st * cs - cp * ss) + w * (cp * st * cs + sp * ss)
    east = u * ct * ss + v * (sp * st * ss + cp * cs) + w * (cp * st * ss - sp * cs)
    down = -u * st + v * sp * ct + w * cp * ct
    lat = _integral(t, north) / (WGS84_A_FT * (1.0 - WGS84_E2) + h0_ft)
    return {"lat_deg": np.degrees(lat), "lon_deg": np.degrees(_integral(t, east) / ((WGS84_A_FT + h0_ft) * np.cos(lat))),
            "h_ft": h0_ft - _integral(t, down), "psi_deg": np.degrees(psi)}


def _integral(t: np.ndarray, f: np.ndarray) -> np.ndarray:
    out = np.zeros_like(f)
    out[1:] = np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(t))
    return out


def _wrapped_deg(a_deg: np.ndarray) -> np.ndarray:
    """Angles in (-180, 180] deg (the record unwraps roll through a 360 deg roll)."""
    return -np.remainder(-np.asarray(a_deg) + 180.0, 360.0) + 180.0


def write(path: str | Path, result, summary: dict, limits, every: int = 1, h0_ft: float | None = None) -> Path:
    """Write the run ``result`` (a :class:`jsbadapt.runner.RunResult`) with its ``summary`` as an ACMI
    file, one frame every ``every`` record samples (and the last); ``limits`` (2, 3) the surfaces' lower
    and upper limits (:meth:`jsbadapt.aircraft.Aircraft.limits`, in their units); ``h0_ft`` the start altitude of a run without JSBSim's position. Written whole: into a
    temporary file beside ``path``, then moved onto it."""
    path = Path(path)
    idx = np.arange(0, len(result.t), max(1, every))
    if len(result.t) and idx[-1] != len(result.t) - 1:
        idx = np.append(idx, len(result.t) - 1)
    x = result.x
    if result.flight is not None:
        where = result.flight
    else:
        where = dead_reckoned(result.t, x, result.V_fps, h0_ft if h0_ft is not None else 0.0)
    deg = np.degrees
    columns = {"lon": where["lon_deg"], "lat": where["lat_deg"], "alt": where["h_ft"] * FT_M,
               "roll": _wrapped_deg(deg(x[:, 5])), "pitch": deg(x[:, 6]), "yaw": np.remainder(where["psi_deg"], 360.0)}
    lower, upper = np.asarray(limits, float)
    norm = np.where(result.surfaces >= 0, result.surfaces / upper, -result.surfaces / lower)   # da, dr, de
    props = {"AOA": deg(x[:, 3]), "AOS": deg(x[:, 4]), "TAS": result.V_fps * FT_M}
    if result.flight is not None:
        props["Mach"] = result.flight["mach"]
        props["VerticalGForce"] = result.flight["nz_g"]
    props.update({"Elevator": norm[:, 2], "Rudder": norm[:, 1], "AileronLeft": norm[:, 0], "AileronRight": -norm[:, 0]})
    title = f"{summary['maneuver']} on {summary['plant']} {summary['aircraft']} at {summary['fc']}"
    lines = ["FileType=text/acmi/tacview", "FileVersion=2.2", f"0,ReferenceTime={REFERENCE_TIME}",
             f"0,Title={title}", f"0,DataSource=jsbadapt {__version__}",
             "0,Comments=" + (f"diverged at {summary['diverged_at_s']:.3f} s: {summary['reason']}"
                              if summary.get("diverged") else "flown to the end")]
    for k, i in enumerate(idx):
        lines.append(f"#{result.t[i]:.3f}")
        pose = "|".join((f"{columns['lon'][i]:.8f}", f"{columns['lat'][i]:.8f}", f"{columns['alt'][i]:.3f}",
                         f"{columns['roll'][i]:.4f}", f"{columns['pitch'][i]:.4f}", f"{columns['yaw'][i]:.4f}"))
        head = f",Name={summary['aircraft']},Type=Air+FixedWing" if k == 0 else ""
        lines.append(f"{AIRCRAFT_ID},T={pose}{head}," + ",".join(f"{n}={v[i]:.5f}" for n, v in props.items()))
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text("\n".join(lines) + "\n", encoding="utf-8")
    os.replace(tmp, path)
    return path


def write_run(path: str | Path, result, summary: dict, aircraft, fc: str, record_hz: float = 100.0) -> Path:
    """:func:`write` for a run of ``aircraft`` (a :class:`jsbadapt.aircraft.Aircraft`) at flight
    condition ``fc``: its surfaces' limits, a frame every ``record_hz`` sample of the record, the
    surrogate's track from the altitude JSBSim flies the condition at (its air raised for its
    turbulence: :func:`jsbadapt.passthrough.air_raised`), so the two plants' tracks start together."""
    spec = aircraft.flight_condition(fc)
    return write(path, result, summary, aircraft.limits(), max(1, int(round(1.0 / (result.dt_s * record_hz)))),
                 spec.altitude_ft + spec.air_raised_ft)


def check_path(path: str | Path) -> Path:
    """``path`` where an ACMI file can be written (an :class:`InputError` if not), before the flight."""
    path = Path(path)
    if path.is_dir():
        raise InputError(f"--acmi {path} is a folder: name the file to write")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(f"--acmi {path}: no folder {parent}")
    if not os.access(parent, os.W_OK):
        raise InputError(f"--acmi {path}: folder {parent} is not writable")
    return path
