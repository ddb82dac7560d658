"""``jsbadapt make-aircraft``: a JSBSim aircraft whose aerodynamics is exactly an Eq. 28 set.

The generated model's moments are the inertias times the Eq. 28 angular accelerations (less
the inertial coupling, which JSBSim's rigid-body equations add back: with a product of inertia
of zero they are exactly ``-i1 q r``, ``i2 p r``, ``-i3 p q``). Lift and side force are
``m V0`` times the Eq. 28 alpha and beta rates' aerodynamic terms, about a trim lift that
balances the weight; drag scales with dynamic pressure and a turbine engine at the centre of
gravity (the stock F100, fuel frozen) lets the autothrottle hold speed. What remains between
this aircraft and the surrogate is the speed variation and the small-angle terms of Eq. 28's
kinematics.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import tomli_w

from . import params as params_mod
from .aircraft import terrain_below_ft
from .errors import InputError
from .params import PLANT_ONLY_NAMES, ParameterSet

G0 = 32.174
# the defaults, the F-16's (its stock f16.xml's weight with fuel and roll inertia): an Eq. 28 set
# carries no mass, so the aircraft made from it takes these unless told
DEFAULT_WEIGHT_LBS, DEFAULT_IXX_SLUG_FT2 = 21000.0, 12289.0
# name, position property, limit deg, rate limit deg/s: wide, as the surrogate has none
# (the paper's Fig. 1 asks 31 deg of aileron of the F-16 sets)
SURFACES = (
    ("aileron", "fcs/aileron-pos-rad", 45.0, 500.0),
    ("rudder", "fcs/rudder-pos-rad", 45.0, 500.0),
    ("elevator", "fcs/elevator-pos-rad", 45.0, 500.0),
)


def inertias(i1: float, i2: float, i3: float, ixx: float) -> tuple[float, float, float]:
    """(Ixx, Iyy, Izz) with Izz - Iyy = i1 Ixx, Izz - Ixx = i2 Iyy, Iyy - Ixx = i3 Izz (the last two
    fix the shape; the first holds to the accuracy the three ratios agree)."""
    izz = ixx * (1.0 + i2) / (1.0 - i2 * i3)
    iyy = ixx + i3 * izz
    if not (izz > 0 and iyy > 0) or not (ixx + iyy >= izz and ixx + izz >= iyy and iyy + izz >= ixx):
        raise InputError(f"inertia ratios i1 {i1:g}, i2 {i2:g}, i3 {i3:g} give no physical inertia")
    return ixx, iyy, izz


def _el(tag, text=None, **attrib):
    e = ET.Element(tag, {k: str(v) for k, v in attrib.items()})
    if text is not None:
        e.text = str(text)
    return e


def _sub(parent, tag, text=None, **attrib):
    e = _el(tag, text, **attrib)
    parent.append(e)
    return e


def P(name):
    return _el("property", name)


def _fn(tag, *items):
    e = _el(tag)
    for i in items:
        e.append(i)
    return e


def _val(v):
    return _el("value", repr(float(v)))


def _prod(*items):
    e = _el("product")
    for i in items:
        e.append(i if isinstance(i, ET.Element) else _val(i))
    return e


def _sum(*items):
    e = _el("sum")
    for i in items:
        e.append(i)
    return e


def _function(name, description, expr):
    f = _el("function", name=name)
    _sub(f, "description", description)
    f.append(expr)
    return f


def _location(parent, name=None, x=0.0, y=0.0, z=0.0):
    loc = _sub(parent, "location", unit="IN", **({"name": name} if name else {}))
    for axis, v in zip("xyz", (x, y, z)):
        _sub(loc, axis, repr(v))
    return loc


def aircraft_xml(ps: ParameterSet, name: str, weight_lbs: float, ixx: float, wing_area_ft2: float = 300.0,
                 span_ft: float = 30.0, chord_ft: float = 11.32, drag_fraction: float = 0.1) -> tuple[str, tuple]:
    """The JSBSim file text, and the inertias it uses."""
    k = ps.known
    ix, iy, iz = inertias(*ps.inertia, ixx)
    m = weight_lbs / G0
    V0 = ps.fc.V_fps
    v = {n: ps.value(n) for n in params_mod.W1_NAMES + params_mod.W2_NAMES + params_mod.WU_NAMES + PLANT_ONLY_NAMES}
    trim = np.radians(ps.trim_u_deg)

    root = _el("fdm_config", name=name, version="2.0", release="ALPHA")
    hdr = _sub(root, "fileheader")
    _sub(hdr, "author", "jsbadapt make-aircraft")
    _sub(hdr, "description", f"Eq. 28 linear aircraft of {ps.fc.name} (M {ps.fc.mach:g}, {ps.fc.altitude_ft:g} ft): "
                             "aerodynamic forces and moments are exactly the parameter set's")
    metrics = _sub(root, "metrics")
    _sub(metrics, "wingarea", repr(wing_area_ft2), unit="FT2")
    _sub(metrics, "wingspan", repr(span_ft), unit="FT")
    _sub(metrics, "chord", repr(chord_ft), unit="FT")
    for loc in ("AERORP", "EYEPOINT", "VRP"):
        _location(metrics, loc)
    mb = _sub(root, "mass_balance")
    for tag, val in (("ixx", ix), ("iyy", iy), ("izz", iz), ("ixy", 0.0), ("ixz", 0.0), ("iyz", 0.0)):
        _sub(mb, tag, repr(float(val)), unit="SLUG*FT2")
    fuel = 3000.0
    _sub(mb, "emptywt", repr(weight_lbs - fuel), unit="LBS")
    _location(mb, "CG")
    _sub(root, "ground_reactions")
    prop = _sub(root, "propulsion")
    eng = _sub(prop, "engine", file="F100-PW-229")
    _sub(eng, "feed", "0")
    thr = _sub(eng, "thruster", file="direct")
    _location(thr)
    orient = _sub(thr, "orient", unit="DEG")
    for a in ("roll", "pitch", "yaw"):
        _sub(orient, a, "0.0")
    tank = _sub(prop, "tank", type="FUEL")
    _location(tank)
    _sub(tank, "capacity", repr(2 * fuel), unit="LBS")
    _sub(tank, "contents", repr(fuel), unit="LBS")
    fcs = _sub(root, "flight_control", name="jsbadapt")
    ch = _sub(fcs, "channel", name="Throttle")
    g = _sub(ch, "pure_gain", name="fcs/throttle-gain")
    _sub(g, "input", "fcs/throttle-cmd-norm")
    _sub(g, "gain", "1.0")
    _sub(g, "output", "fcs/throttle-pos-norm")

    aero = _sub(root, "aerodynamics")
    aero.append(_function("jsbadapt/dalpha-rad", "alpha - alpha0", _sum(P("aero/alpha-rad"), _val(-k.alpha0))))
    for (sname, pos, *_), t0 in zip(SURFACES, trim):
        aero.append(_function(f"jsbadapt/d{sname[0]}-rad", f"{sname} deflection from trim",
                              _sum(P(pos), _val(-t0))))
    aero.append(_function("jsbadapt/gravity-z", "(g0/V0)(cos theta cos phi - cos theta0)",
                          _sum(_prod(k.g0_V, _fn("cos", P("attitude/theta-rad")), _fn("cos", P("attitude/phi-rad"))),
                               _val(-k.g0_V * math.cos(k.theta0)))))
    D = lambda: P("jsbadapt/dalpha-rad")  # noqa: E731  a fresh element each use: a node has one parent
    roll = _sum(_prod(v["l_beta"], P("aero/beta-rad")), _prod(v["l_p"], P("velocities/p-rad_sec")),
                _prod(v["l_q"], P("velocities/q-rad_sec")), _prod(v["l_r"], P("velocities/r-rad_sec")),
                _prod(v["l_beta_alpha"], P("aero/beta-rad"), D()), _prod(v["l_r_alpha"], P("velocities/r-rad_sec"), D()),
                _prod(v["l_delta_a"], P("jsbadapt/da-rad")), _prod(v["l_alpha_delta_a"], D(), P("jsbadapt/da-rad")),
                _prod(v["l_delta_r"], P("jsbadapt/dr-rad")))
    pitch = _sum(_prod(v["m_alpha"], D()), _prod(v["m_q"], P("velocities/q-rad_sec")),
                 _prod(-v["m_alpha_dot"], P("velocities/p-rad_sec"), P("aero/beta-rad")),
                 _prod(v["m_alpha_dot"], P("jsbadapt/gravity-z")), _prod(v["m_delta_e"], P("jsbadapt/de-rad")))
    yaw = _sum(_prod(v["n_beta"], P("aero/beta-rad")), _prod(v["n_r"], P("velocities/r-rad_sec")),
               _prod(v["n_p"], P("velocities/p-rad_sec")), _prod(v["n_p_alpha"], P("velocities/p-rad_sec"), D()),
               _prod(v["n_q"], P("velocities/q-rad_sec")),
               _prod(v["n_delta_a"], P("jsbadapt/da-rad")), _prod(v["n_alpha_delta_a"], D(), P("jsbadapt/da-rad")),
               _prod(v["n_delta_r"], P("jsbadapt/dr-rad")))
    # level trim at alpha0: lift carries the weight (JSBSim's gravity at the condition, the set's
    # g0) less the thrust's share, the thrust balancing the drag
    drag0 = drag_fraction * weight_lbs
    lift0 = m * ps.fc.g0_fps2 - drag0 * math.tan(k.alpha0)
    lift = _sum(_val(lift0), _prod(-m * V0 * v["z_alpha"], D()), _prod(-m * V0 * v["z_delta_e"], P("jsbadapt/de-rad")))
    side = _sum(_prod(m * V0 * v["y_beta"], P("aero/beta-rad")), _prod(m * V0 * v["y_delta_a"], P("jsbadapt/da-rad")),
                _prod(m * V0 * v["y_delta_r"], P("jsbadapt/dr-rad")))
    for axis, fname, desc, expr in (
            ("DRAG", "aero/force/drag-lbs", "drag, a fraction of the weight at the trim's dynamic pressure",
             _prod(drag0, P("aero/qbar-psf"), _el("value", "INV_QBAR0"))),
            ("SIDE", "aero/force/side-lbs", "m V0 (y_beta beta + y_delta_a da + y_delta_r dr)", side),
            ("LIFT", "aero/force/lift-lbs", "trim lift - m V0 (z_alpha dalpha + z_delta_e de)", lift),
            ("ROLL", "aero/moment/roll-lbsft", "Ixx x the Eq. 28 rolling acceleration (aerodynamic part)",
             _prod(ix, roll)),
            ("PITCH", "aero/moment/pitch-lbsft", "Iyy x the Eq. 28 pitching acceleration (aerodynamic part)",
             _prod(iy, pitch)),
            ("YAW", "aero/moment/yaw-lbsft", "Izz x the Eq. 28 yawing acceleration (aerodynamic part)",
             _prod(iz, yaw))):
        ax = _sub(aero, "axis", name=axis)
        ax.append(_function(fname, desc, expr))
    ET.indent(root, space=" ")
    return ET.tostring(root, encoding="unicode"), (ix, iy, iz)


def make_aircraft(params_path: str | Path, out_dir: str | Path, name: str | None = None,
                  weight_lbs: float = DEFAULT_WEIGHT_LBS, ixx: float = DEFAULT_IXX_SLUG_FT2) -> Path:
    """Write ``out_dir``: the JSBSim model, its ``aircraft.toml`` and its parameter set."""
    ps = params_mod.load(params_path)
    out = Path(out_dir)
    name = name or out.name
    if not name.replace("-", "").replace("_", "").isalnum():
        raise InputError(f"aircraft name {name!r}: letters, digits, - and _ only")
    if not (math.isfinite(weight_lbs) and weight_lbs > 3000 and math.isfinite(ixx) and ixx > 0):
        raise InputError("weight must exceed 3,000 lb (the fuel) and Ixx must be positive")
    text, (ix, iy, iz) = aircraft_xml(ps, name, weight_lbs, ixx)
    out.mkdir(parents=True, exist_ok=True)
    # drag = D0 qbar / qbar0: the trim's dynamic pressure, from the standard atmosphere at the condition
    qbar0 = 0.5 * _density_slug_ft3(ps.fc.altitude_ft) * ps.fc.V_fps ** 2
    (out / f"{name}.xml").write_text('<?xml version="1.0"?>\n' + text.replace("INV_QBAR0", repr(1.0 / qbar0)))
    fcname = ps.fc.name or "FC1"
    data = {
        "name": name,
        "description": f"Eq. 28 linear aircraft made by jsbadapt make-aircraft from {Path(params_path).name}",
        "jsbsim_model": name,
        "jsbsim_model_dir": ".",
        "remove_channels": [],
        "surface": [{"name": s, "output": o, "limit_deg": lim, "rate_limit_deg_s": rate,
                     "trim_inputs": [[f"fcs/{s}-cmd-norm", math.radians(lim)]] + (
                         [["fcs/pitch-trim-cmd-norm", math.radians(lim)]] if s == "elevator" else []),
                     "sign": "as the parameter set's control derivatives"} for s, o, lim, rate in SURFACES],
        "initial_properties": {"propulsion/fuel_freeze": 1.0, "gear/gear-cmd-norm": 0.0},
        "flight_condition": {fcname: {"mach": ps.fc.mach, "altitude_ft": ps.fc.altitude_ft,
                                      "terrain_elevation_ft": terrain_below_ft(ps.fc.altitude_ft)}},
    }
    (out / "aircraft.toml").write_text(
        f"# made by: jsbadapt make-aircraft {params_path} {out_dir}\n" + tomli_w.dumps(data))
    from dataclasses import replace
    own = replace(ps, inertia=np.array([(iz - iy) / ix, (iz - ix) / iy, (iy - ix) / iz]), identification={})
    params_mod.save(own, out / f"{fcname}.toml",
                    f"The set {name} was made from ({params_path}), with the inertia ratios of its own inertias.")
    return out


def _density_slug_ft3(h_ft: float) -> float:
    """ISA density below 36,089 ft (slug/ft^3)."""
    T = 518.67 - 0.00356616 * h_ft
    return 0.0023769 * (T / 518.67) ** 4.2561
