"""``jsbadapt onboard MODEL``: an aircraft folder for a JSBSim model, from the model alone.

It reads the model's aerodynamics for the flight-control properties it reads (``fcs/...``), sorts
them into the roll, yaw and pitch controls by name (aileron, rudder, elevator), and follows each
back through the FCS components that write it to the pilot's command: on the way it collects the
position range (``aerosurface_scale``, ``clipto``, a ``kinematic``'s traverse), the rate (a
``kinematic``'s travel times, an ``actuator``'s ``rate_limit``), the sign and scale from the command
(``pure_gain``, negated inputs, the range), and the FCS channels to remove. Several outputs on
one axis (two ailerons) become one surface with gains, the first output's units (rad or
normalised) the surface's. Properties the aerodynamics reads that the removed channels computed
keep their value at zero commands, as constants.

Then it trims at each flight condition (the nearest trimmable Mach where it cannot, with the
reason), identifies the Eq. 28 set there, derives ``[control_signs]`` from the sets, and writes the
paper's Fig. 1 and Fig. 3 maneuvers with the command generator's poles scaled to the identified
roll and pitch authority, each flown on JSBSim with ``jsbadapt fly``'s default law and slowed where
that law does not fly it (a short tuning run: the authority alone does not say what the law can
follow). Where the ground ends a maneuver's slowdowns before one flies (the paper's Fig. 1 pull held
through a slow roll at sea level), the condition is trimmed higher, with the reason.
"""

from __future__ import annotations

import json
import math
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import NamedTuple

import numpy as np

from . import maneuvers
from . import params as params_mod
from .aircraft import CONTROL_SIGN_NAMES, load_aircraft, terrain_below_ft
from .command import PAPER_POLES
from .errors import InputError, TrimError
from .identification import POORLY_EXCITED, JSBSimEvaluator, identify
from .kernels import DEPARTURE_REASONS, GROUND_CONTACT
from .schemas import SURFACE_AXES

AXES = ("roll", "yaw", "pitch")      # the law's u = (da, dr, de)
AXIS_WORDS = {"roll": "aileron", "yaw": "rudder", "pitch": "elevator"}
# the commands JSBSim's trim moves on each axis (FGTrim's tAileron, tRudder, tElevator and tPitchTrim)
TRIM_COMMANDS = {"roll": ("fcs/aileron-cmd-norm",), "yaw": ("fcs/rudder-cmd-norm",),
                 "pitch": ("fcs/elevator-cmd-norm", "fcs/pitch-trim-cmd-norm")}
# the paper's two flight conditions (Sec. VI)
PAPER_CONDITIONS = (("FC1", 0.9, 20000.0), ("FC2", 0.7, 0.0))
# a surface whose path has no rate limit: full travel in this time (the stock F-16's kinematics' 0.3 s)
DEFAULT_TRAVEL_S = 0.3
# the nearest trimmable condition: Mach steps either side, up to this far
MACH_STEP, MACH_SEARCH = 0.05, 0.5
# the share of the full-aileron steady roll rate (and of the elevator's pitch acceleration) a
# maneuver's command may ask: f16-fig1's poles (-0.8 against the paper's -1.5) ask the F-16 at FC1
# for 60 % of its 2.93 rad/s
AUTHORITY_SHARE = 0.6
# the paper's targets: Fig. 1 (phi, alpha, beta) and Fig. 3 (phi, theta, beta), deg
FIG_TARGETS = {"fig1": ("phi-alpha-beta", (360.0, 10.0, 0.0), "Fig. 1", "paper-fig1"),
               "fig3": ("phi-theta-beta", (60.0, 40.0, 0.0), "Fig. 3", "paper-fig3")}
# the paper's published figures beside each (e_m, u_m, p_m; Fig. 3's u bound)
FIG_REFERENCE = {"fig1": {"e_max_deg": [0.26, 0.11, 0.013], "u_max_deg": [23.9, 8.7, 3.6], "p_max_deg_s": 235.5},
                 "fig3": {"e_max_deg": [0.026, 0.016, 0.0074], "u_bound_deg": 6.0}}
PAPER_SEGMENT_S = 5.0
FCS_PROPERTY = re.compile(r"fcs/[A-Za-z0-9_\-\[\]]+")     # a flight-control property, in a model's text
# a maneuver the default law does not fly (diverged, or beyond the paper's Fig. 1 e_m): its poles
# this much slower, at most this many times
SLOWER, SLOWDOWNS = 0.8, 5
# one that no pole speed flies and whose elevator sat at its travel in more than this share of the
# steps: its pitch target (Fig. 1's alpha, Fig. 3's theta) this much smaller, at most this many times
# (slower poles ask no less elevator of a held pull: an airliner's elevator holds no 40 deg climb at
# M 0.9)
ELEVATOR_HELD_SHARE = 0.01
SMALLER, SHRINKS = 0.8, 5
# a condition where a maneuver's path meets the ground at every pole speed: trimmed this much
# higher, at most this high (ft)
CLIMB_FT, CLIMB_MAX_FT = 5000.0, 15000.0


@dataclass
class Output:
    """One property the aerodynamics reads on an axis, and what its FCS path says of it."""

    prop: str
    units: str                              # "rad" or "norm"
    lower: float                            # its range, in its units
    upper: float
    rate: float | None = None               # travel rate, its units per second (None: the path has none)
    rate_lo: float | None = None            # on its lower and upper side, where a range scales them apart
    rate_hi: float | None = None
    channels: set = field(default_factory=set)
    commands: dict = field(default_factory=dict)    # pilot command property: gain to this output


@dataclass
class FoundSurface:
    """One surface as found: its outputs with their gains from the first, whose units are its own;
    limits and rates in those units; the trim commands with their scale to them."""

    axis: str
    outputs: list
    lower: float
    upper: float
    rate_decr: float
    rate_incr: float
    rate_source: str
    trim_inputs: list

    @property
    def units(self) -> str:
        return self.outputs[0][0].units


def model_file(model: str) -> tuple[Path, str, Path | None]:
    """(the model's XML file, its name, its folder when given as a path rather than a stock name)."""
    from .passthrough import stock_root
    candidate = Path(model)
    stock = stock_root() / "aircraft" / model / f"{model}.xml"
    # a folder of that name that holds no model (an onboarded aircraft's, say) leaves a stock name its model
    if candidate.is_dir() and not (stock.is_file() and candidate.name == model
                                   and not (candidate / f"{model}.xml").is_file()):
        path = candidate / f"{candidate.name}.xml"
        if not path.is_file():
            raise InputError(f"{model}: a model folder holds <its name>.xml; no {path.name} there")
        return path, candidate.name, candidate.resolve()
    path = stock
    if not path.is_file():
        raise InputError(f"unknown JSBSim model {model!r}: no {path} (a stock model's name, or a model folder)")
    return path, model, None


def _property_of(component: ET.Element) -> str | None:
    """The property a component writes under its own name (JSBSim's: fcs/ + the name, lower case, - for spaces)."""
    name = component.get("name")
    if not name:
        return None
    return name if "/" in name else "fcs/" + re.sub(r"[^a-z0-9_\-/\[\]]", "-", name.lower().strip())


def _components(parts) -> dict:
    """property -> (component, channel name) of its last writer in the FCS (:func:`fcs_parts`)."""
    writers = {}
    for _, holder in parts:
        for ch in holder.findall("channel"):
            for comp in ch:
                if comp.get("name") is None:
                    continue
                outs = [(o.text or "").strip() for o in comp.findall("output")]
                own = _property_of(comp)
                for prop in [own] + outs:
                    if prop:
                        writers[prop] = (comp, ch.get("name"))     # JSBSim runs them in order: the last wins
    return writers


def _inputs(comp: ET.Element) -> list[tuple[str, float]]:
    """A component's input properties with the sign they enter with."""
    props = [(i.text or "").strip() for i in comp.findall("input")]
    if comp.tag == "switch":     # its values name properties (or are numbers)
        props = [v.get("value") for v in comp.iter() if v.tag in ("default", "test") and v.get("value")]
    out = []
    for p in props:
        sign = -1.0 if p.startswith("-") else 1.0
        p = p.lstrip("-").strip()
        if p and not _is_number(p):
            out.append((p, sign))
    return out


def _is_number(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


def _number(el: ET.Element | None, tag: str, default: float | None = None) -> float | None:
    text = el.findtext(tag) if el is not None else None
    return float(text) if text is not None and _is_number(text.strip()) else default


def _range(comp: ET.Element) -> tuple[float, float] | None:
    """The range a component limits its output to, in its output's units, or None."""
    gain = _number(comp, "gain", 1.0)
    if comp.tag == "aerosurface_scale" and comp.find("range") is not None:
        lo, hi = _number(comp.find("range"), "min", -1.0) * gain, _number(comp.find("range"), "max", 1.0) * gain
        return min(lo, hi), max(lo, hi)
    if comp.find("clipto") is not None:
        c = comp.find("clipto")
        lo, hi = _number(c, "min"), _number(c, "max")
        if lo is not None and hi is not None:
            return min(lo, hi) * gain, max(lo, hi) * gain
    if comp.tag == "kinematic":
        pos = [_number(s, "position") for s in comp.findall("traverse/setting")]
        if pos and None not in pos:
            return min(pos), max(pos)
    return None


def _slopes(comp: ET.Element) -> tuple[float, float]:
    """d(output)/d(input) of a component on its output's lower and upper side (1, 1 where not a gain)."""
    gain = _number(comp, "gain", 1.0)
    if comp.tag == "aerosurface_scale":
        r, d = comp.find("range"), comp.find("domain")
        rlo, rhi = _number(r, "min", -1.0), _number(r, "max", 1.0)
        dlo, dhi = _number(d, "min", -1.0), _number(d, "max", 1.0)
        lo = rlo / dlo if dlo else 1.0
        hi = rhi / dhi if dhi else 1.0
        return abs(lo * gain), abs(hi * gain)
    if comp.tag == "pure_gain":
        return abs(gain), abs(gain)
    return 1.0, 1.0


def _gain_sign(comp: ET.Element) -> float:
    return -1.0 if comp.tag in ("pure_gain", "aerosurface_scale") and _number(comp, "gain", 1.0) < 0 else 1.0


def _kinematic_rate(comp: ET.Element) -> float | None:
    """The slowest travel rate of a kinematic's traverse (its units per second)."""
    settings = [(_number(s, "position"), _number(s, "time")) for s in comp.findall("traverse/setting")]
    rates = [abs(b[0] - a[0]) / b[1] for a, b in zip(settings, settings[1:]) if b[1] and b[1] > 0]
    return min(rates) if rates else None


def trace(prop: str, writers: dict) -> Output:
    """Follow ``prop`` back through the FCS components that write it (see the module's docstring)."""
    units = "norm" if prop.endswith("-norm") else "rad" if prop.endswith("-rad") else None
    if units is None:
        raise InputError(f"{prop}: the aerodynamics reads a surface in units other than rad or normalised")
    out = Output(prop, units, -math.inf, math.inf)
    seen = set()

    def walk(p: str, sign: float, lo_slope: float, hi_slope: float, linear: bool) -> None:
        if p in seen or p not in writers:
            if p.endswith("-cmd-norm") and linear and p not in out.commands:
                out.commands[p] = sign * 0.5 * (lo_slope + hi_slope)
            return
        seen.add(p)
        comp, channel = writers[p]
        out.channels.add(channel)
        if out.lower == -math.inf:
            rng = _range(comp)
            if rng is not None:       # the first range up the path, scaled to the output
                a, b = rng
                a, b = (a * lo_slope, b * hi_slope) if sign > 0 else (-b * lo_slope, -a * hi_slope)
                out.lower, out.upper = min(a, b), max(a, b)
        rate = None
        if comp.tag == "kinematic":
            rate = _kinematic_rate(comp)
        elif comp.tag == "actuator" and _number(comp, "rate_limit") is not None:
            rate = _number(comp, "rate_limit")
        if rate is not None and out.rate is None:
            out.rate_lo, out.rate_hi = rate * lo_slope, rate * hi_slope
            out.rate = min(out.rate_lo, out.rate_hi)
        s_lo, s_hi = _slopes(comp)
        sign *= _gain_sign(comp)
        lo_slope, hi_slope = (lo_slope * s_lo, hi_slope * s_hi) if sign > 0 else (lo_slope * s_hi, hi_slope * s_lo)
        # a PID or a table of the state is no fixed gain from the command
        linear = linear and comp.tag in ("summer", "pure_gain", "aerosurface_scale", "kinematic", "actuator",
                                         "switch", "scheduled_gain", "lag_filter")
        for q, s in _inputs(comp):
            walk(q, sign * s, lo_slope, hi_slope, linear)

    walk(prop, 1.0, 1.0, 1.0, True)
    return out


@dataclass
class ModelReading:
    """What :func:`read_model` found in a JSBSim model."""

    path: Path
    name: str
    folder: Path | None
    surfaces: list           # FoundSurface, in the law's order
    remove_channels: list
    derived: dict            # property: constant
    engines: int
    description: str
    reads_altitude: tuple = ()    # passthrough.altitude_readers: an air raised would move them


def _aero_properties(root: ET.Element) -> list[str]:
    aero = root.find("aerodynamics")
    if aero is None:
        raise InputError("the model has no <aerodynamics>")
    return sorted(set(FCS_PROPERTY.findall(ET.tostring(aero, encoding="unicode"))))


def _read_elsewhere(root: ET.Element, parts, removed: set) -> list[str]:
    """The fcs/ properties the model reads outside the channels ``removed``."""
    fcs = {id(el) for el, _ in parts}
    text = [ET.tostring(el, encoding="unicode") for el in root if id(el) not in fcs]
    for _, holder in parts:
        text += [ET.tostring(c, encoding="unicode") for c in holder
                 if c.tag != "channel" or c.get("name") not in removed]
    return sorted(set(FCS_PROPERTY.findall("".join(text))))


def _axis(prop: str) -> str | None:
    name = prop.removeprefix("fcs/")
    if name.startswith("mag-"):      # JSBSim's own |deflection|, which follows the deflection
        return None
    for axis, word in AXIS_WORDS.items():
        if word in name:
            return axis
    return None


def read_model(model: str, rate_limits=None) -> ModelReading:
    """Read a stock model (by name) or a model folder: its surfaces, channels to remove, engines.

    ``rate_limits`` (3,) or None: each surface's rate limit (deg/s for a rad surface, 1/s for a
    normalised one) where the user knows better than the model."""
    path, name, folder = model_file(model)
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise InputError(f"{path}: not a readable JSBSim model ({exc})") from None
    from .passthrough import fcs_parts
    parts = fcs_parts(root, path)
    writers = _components(parts)
    by_axis: dict = {a: [] for a in AXES}
    for prop in _aero_properties(root):
        axis = _axis(prop)
        if axis is not None and (prop in writers):
            by_axis[axis].append(trace(prop, writers))
    surfaces, removed = [], set()
    for i, axis in enumerate(AXES):
        outs = by_axis[axis]
        if not outs:
            raise InputError(f"{name}: its aerodynamics reads no {AXIS_WORDS[axis]} position the FCS writes "
                             f"(no {axis} control found)")
        outs.sort(key=lambda o: (o.units != "rad", o.prop))     # a rad output first: the surface's units
        for o in outs:
            if not math.isfinite(o.lower):
                raise InputError(f"{name}: no range limits {o.prop} on its way from the pilot's command")
            removed |= o.channels
        override = None if rate_limits is None else rate_limits[i]
        surfaces.append(_surface(axis, outs, override))
    outputs = {o.prop for s in surfaces for o, _ in s.outputs}
    # what the rest of the model reads that the removed channels wrote: its value at zero commands
    # (filled in by _constants)
    derived = {p: 0.0 for p in _read_elsewhere(root, parts, removed) if p in writers and writers[p][1] in removed
               and p not in outputs}
    engines = len(root.findall("propulsion/engine"))
    header = root.find("fileheader")
    description = (header.findtext("description") or "").strip() if header is not None else ""
    from .passthrough import altitude_readers
    reading = ModelReading(path, name, folder, surfaces, sorted(removed), derived, engines, description,
                           altitude_readers(path))
    reading.derived = _constants(reading)
    return reading


def _surface(axis: str, outs: list, rate_override: float | None) -> FoundSurface:
    """One surface from its outputs: the first's units, the others with their gain from it."""
    first = outs[0]
    command = TRIM_COMMANDS[axis][0]

    def lin(o: Output) -> float:
        g = o.commands.get(command)
        return g if g else max(abs(o.lower), abs(o.upper))
    base = lin(first)
    gains = [(o, lin(o) / base) for o in outs]
    lower, upper = -math.inf, math.inf
    for o, g in gains:     # the surface's range keeps every output within its own
        a, b = sorted((o.lower / g, o.upper / g))
        lower, upper = max(lower, a), min(upper, b)
    scale = math.radians(1.0) if first.units == "rad" else 1.0
    if rate_override is not None:
        decr = incr = rate_override * scale
        source = "given"
    elif first.rate is not None:
        decr, incr = first.rate_lo, first.rate_hi
        source = "the model's"
    else:
        decr = incr = (upper - lower) / DEFAULT_TRAVEL_S
        source = f"none in the model: full travel in {DEFAULT_TRAVEL_S:g} s assumed"
    trim_inputs = [(c, first.commands.get(c) or max(abs(lower), abs(upper))) for c in TRIM_COMMANDS[axis]]
    return FoundSurface(axis, gains, lower, upper, decr, incr, source, trim_inputs)


def _constants(r: ModelReading) -> dict:
    """The derived properties' values in the stock model at rest with zero commands."""
    if not r.derived:
        return {}
    import jsbsim
    from .passthrough import captured_stdout, stock_root
    with captured_stdout():
        fdm = jsbsim.FGFDMExec(str(stock_root()), None)
        fdm.set_debug_level(0)
        if r.folder is not None:
            fdm.set_aircraft_path(str(r.folder.parent))
        ok = fdm.load_model(r.name)
        if ok:
            fdm["ic/h-sl-ft"] = 20000.0
            fdm["ic/mach"] = 0.5
            fdm.run_ic()
    if not ok:
        raise InputError(f"JSBSim could not load the model {r.name}")
    return {p: 0.0 if abs(fdm[p]) < 1e-12 else float(fdm[p]) for p in r.derived}


def _toml(table: dict) -> str:
    """Key = value lines, lists inline (JSON's syntax for numbers, strings and lists is TOML's)."""
    def key(k):
        return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else json.dumps(k)
    return "\n".join(f"{key(k)} = {json.dumps(v)}" for k, v in table.items())


def _surface_table(s: FoundSurface) -> dict:
    name = AXIS_WORDS[s.axis]
    t: dict = {"name": name}
    if len(s.outputs) == 1 and s.outputs[0][1] == 1.0:
        t["output"] = s.outputs[0][0].prop
    else:
        t["outputs"] = [[o.prop, float(g)] for o, g in s.outputs]
    if s.units == "rad":
        lo, hi = math.degrees(s.lower), math.degrees(s.upper)
        if math.isclose(-lo, hi, rel_tol=1e-12):
            t["limit_deg"] = round(hi, 9)
        else:
            t["limits_deg"] = [round(lo, 9), round(hi, 9)]
        rates = [round(math.degrees(s.rate_decr), 9), round(math.degrees(s.rate_incr), 9)]
        t["rate_limit_deg_s"] = rates[0] if rates[0] == rates[1] else rates
    else:
        t["limits_norm"] = [round(s.lower, 9), round(s.upper, 9)]
        rates = [round(s.rate_decr, 9), round(s.rate_incr, 9)]
        t["rate_limit_norm_s"] = rates[0] if rates[0] == rates[1] else rates
    t["trim_inputs"] = [[c, float(g)] for c, g in s.trim_inputs]
    return t


# the control derivatives of a surface on another axis: [control_signs] may do without their signs
CROSS_DERIVATIVES = ("l_delta_r", "n_delta_a")
# each surface's own control derivative, and what its positive sign means
OWN_DERIVATIVE = {"roll": ("da", "l_delta_a", "rolling moment (right wing down)"),
                  "yaw": ("dr", "n_delta_r", "yawing moment (nose right)"),
                  "pitch": ("de", "m_delta_e", "pitching moment (nose up)")}


def _sign_text(axis: str, sets: dict) -> str:
    """What a positive deflection does, as every identified set says (``sign`` is for people)."""
    short, name, moment = OWN_DERIVATIVE[axis]
    values = {fc: ps.value(name) for fc, ps in sets.items()}
    if not values:
        return ""
    signs = {v > 0 for v in values.values()}
    if len(signs) > 1:
        return f"positive {short}: {name} changes sign between the conditions (" + \
            ", ".join(f"{fc} {v:+.3g}" for fc, v in values.items()) + ")"
    up = signs.pop()
    return f"positive {short}: {'a positive' if up else 'a negative'} {moment} ({name} {'>' if up else '<'} 0)"


def aircraft_text(r: ModelReading, name: str, conditions: dict, command: str,
                  control_signs: dict | None = None, notes: dict | None = None, sets: dict | None = None) -> str:
    """The commented ``aircraft.toml``: ``conditions`` name -> (mach, altitude_ft); ``sets`` the
    identified parameter sets by condition, once there are any."""
    jsbsim_dir = {} if r.folder is None else {"jsbsim_model_dir": str(r.folder)}
    head = {"name": name, "description": f"{r.description or r.name} (JSBSim model {r.name}), flown through a "
                                         "pass-through FCS", "jsbsim_model": r.name, **jsbsim_dir,
            "remove_channels": r.remove_channels}
    lines = [f"# made by: {command}", f"# The JSBSim model {r.name!r} ({r.path}), its flight control replaced by "
             "direct surface actuators.", _toml(head), "",
             "# Surfaces in the law's order u = (da, dr, de): the roll, yaw and pitch controls. Found where the",
             "# aerodynamics reads them, followed back through the FCS to the pilot's command. Angles in deg,",
             "# rates in deg/s (a normalised surface: its own units, per second)."]
    for s in r.surfaces:
        lines += ["", f"# {s.axis}: " + ", ".join(f"{o.prop} ({o.units}, x{g:.4g})" for o, g in s.outputs)
                  + f"; rate limit {s.rate_source}",
                  "[[surface]]", _toml({**_surface_table(s), **({"sign": _sign_text(s.axis, sets)} if sets else {})})]
    if r.derived:
        lines += ["", "# Properties the aerodynamics reads that the removed channels computed: their value at "
                      "zero commands.", "[derived_properties]"]
        lines.append(_toml(r.derived))
    lines += ["", "# Gear up, speedbrake in: set once after loading.", "[initial_properties]",
              '"gear/gear-cmd-norm" = 0.0', '"gear/gear-pos-norm" = 0.0', '"fcs/speedbrake-cmd-norm" = 0.0']
    for fc, (mach, alt) in conditions.items():
        lines += ["", f"[flight_condition.{fc}]"]
        if notes and notes.get(fc):
            lines.append(f"# {notes[fc]}")
        lines += [f"mach = {mach!r}", f"altitude_ft = {alt!r}"]
        if terrain_below_ft(alt) < 0.0:
            lines += ["# the stock runway sits at sea level: lower the terrain so sea-level air can be flown (the air is raised over it)",
                      f"terrain_elevation_ft = {terrain_below_ft(alt)!r}"]
            if r.reads_altitude:
                lines += [f"# its model {r.reads_altitude[0]}, which a raised air would move: the air stays, and the "
                          "turbulence is JSBSim's at the altitude above sea level", f"turbulence_height_ft = {alt!r}"]
    if control_signs:
        lines += ["", "# The paper's Remark 1: the signs of the control derivatives, as every identified set here has "
                      "them."]
        unknown = [n for n in CONTROL_SIGN_NAMES if n not in control_signs]
        if unknown:
            lines.append(f"# Left out, their signs not settled by the sets: {', '.join(unknown)}.")
        lines += ["[control_signs]", _toml(control_signs)]
    return "\n".join(lines) + "\n"


def parse_condition(text: str) -> tuple[str, float, float]:
    """``NAME=MACH@ALT_FT`` (FC3=0.6@10000)."""
    m = re.fullmatch(r"\s*([A-Za-z][A-Za-z0-9_-]*)=([0-9.eE+-]+)@([0-9.eE+-]+)\s*", text)
    try:
        name, mach, alt = m.group(1), float(m.group(2)), float(m.group(3))
    except (AttributeError, ValueError):
        raise InputError(f"--fc {text!r}: NAME=MACH@ALT_FT, e.g. FC1=0.9@20000") from None
    if not (math.isfinite(mach) and 0 < mach < 5 and math.isfinite(alt) and -1000 <= alt <= 100000):
        raise InputError(f"--fc {text!r}: Mach in (0, 5), altitude in [-1000, 100000] ft")
    return name, mach, alt


def control_signs(sets: dict) -> tuple[dict | None, str]:
    """``[control_signs]`` from the identified sets, or None and why not. A cross derivative
    (l_delta_r, n_delta_a) whose sign the sets do not settle (poorly identified, or they disagree) is
    left out, the rest kept (the projection bounds it by the ceiling only); the reason is returned
    with the signs. A surface's own derivative unsettled refuses them all."""
    signs, left_out = {}, []
    for n in CONTROL_SIGN_NAMES:
        seen = {fc: ps.value(n) for fc, ps in sets.items()}
        poor = [fc for fc, ps in sets.items() if ps.identification["rel_std_error"][n] > POORLY_EXCITED]
        why = ""
        if poor:
            why = f"{n} poorly identified at {poor[0]} (relative standard error " \
                  f"{sets[poor[0]].identification['rel_std_error'][n]:.2f})"
        elif len({np.sign(v) for v in seen.values()}) != 1:
            why = f"the sets disagree on the sign of {n} (" + ", ".join(f"{fc} {v:+.3g}" for fc, v in seen.items()) + ")"
        if why and n in CROSS_DERIVATIVES:
            left_out.append(why)
        elif why:
            return None, why
        else:
            signs[n] = int(np.sign(next(iter(seen.values()))))
    from .law import control_constraints
    from .schemas import ControlSigns
    lo, hi = ControlSigns.model_fields["alpha_envelope_deg"].default
    try:       # signs whose constrained set holds a singular Dh are no use to the projection
        control_constraints(signs, (math.radians(lo), math.radians(hi)), next(iter(sets.values())).wu)
    except InputError as exc:
        return None, str(exc)
    return signs, "; ".join(left_out)


def _room(ps, ac, i: int, positive_effect: bool, wu_name: str) -> float:
    """How far surface ``i`` can move from trim in the direction that makes a positive moment."""
    trim = math.radians(ps.trim_u_deg[i])
    up = ps.value(wu_name) > 0
    s = ac.surfaces[i]
    return (s.upper - trim) if up == positive_effect else (trim - s.lower)


def authority(ps, ac) -> dict:
    """The roll and pitch authority of a set: the full-aileron steady roll rate (rad/s) and the
    full-elevator pitch acceleration (rad/s^2), towards positive roll and nose up."""
    l_p = ps.value("l_p")
    room_a = _room(ps, ac, 0, True, "l_delta_a")
    p_full = abs(ps.value("l_delta_a")) * room_a / abs(l_p) if l_p < 0 else math.inf
    qdot_full = abs(ps.value("m_delta_e")) * _room(ps, ac, 2, True, "m_delta_e")
    return {"p_full_rad_s": p_full, "qdot_full_rad_s2": qdot_full}


def pole_scale(auth: dict, targets_deg) -> float:
    """The factor on the paper's poles that asks at most :data:`AUTHORITY_SHARE` of the authority
    (1 at most: never faster than the paper's)."""
    from .command import coefficients, discretised
    Ad, Bd = discretised(coefficients(PAPER_POLES), 1e-3)
    z, rate, accel = np.zeros(3), 0.0, 0.0
    for _ in range(20000):        # the paper's generator's unit step: its peak rate and acceleration
        z = Ad @ z + Bd
        rate, accel = max(rate, abs(z[1])), max(accel, abs(z[2]))
    roll, pitch = math.radians(abs(targets_deg[0])), math.radians(abs(targets_deg[1]))
    s_roll = AUTHORITY_SHARE * auth["p_full_rad_s"] / (rate * roll) if roll else math.inf
    s_pitch = math.sqrt(AUTHORITY_SHARE * auth["qdot_full_rad_s2"] / (accel * pitch)) if pitch else math.inf
    return min(1.0, s_roll, s_pitch)


def maneuver_text(kind: str, fc: str, scale: float, name: str, command: str, slowed: int = 0,
                  shrunk: int = 0) -> str:
    """The maneuver file: the paper's targets of ``kind`` at ``fc``, the pitch target ``shrunk``
    times :data:`SMALLER`, its poles x ``scale``, each segment as long as the slower generator needs
    (the paper's 5 s at scale 1)."""
    outputs, targets, fig, paper = FIG_TARGETS[kind]
    targets = (targets[0], round(targets[1] * SMALLER ** shrunk, 4), targets[2])
    segment = max(PAPER_SEGMENT_S, math.ceil(0.8 * PAPER_SEGMENT_S / scale))
    why = f", then {slowed} x {SLOWER:g} slower for the default law to fly it" if slowed else ""
    smaller = (f"; its pitch target {shrunk} x {SMALLER:g} smaller, {targets[1]:g} deg: at the paper's the "
               "elevator sat at its travel" if shrunk else "")
    source = f"Singh & Steinberg, {fig}" + (" (at the paper's pitch target, not this one's)" if shrunk else "")
    head = {"name": f"{name}-{kind}-{fc}",
            "description": f"the paper's {fig} targets on {name} at {fc}, its command poles x {scale:.3g} "
                           f"({paper}'s scaled to {name}'s roll and pitch authority{why}{smaller})",
            "outputs": outputs, "fc": fc, "duration_s": float(2 * segment),
            "command_poles": [[round(p.real * scale, 4), round(p.imag * scale, 4)] for p in PAPER_POLES]}
    return "\n".join([f"# made by: {command}", _toml(head), "", "[[segment]]",
                      _toml({"start_s": 0.0, "target_deg": list(targets)}), "", "[[segment]]",
                      _toml({"start_s": float(segment), "target_deg": [0.0, "trim", 0.0]}), "",
                      "# the paper's published figures for this maneuver, shown beside a run's", "[reference]",
                      _toml({"source": source, **FIG_REFERENCE[kind]})]) + "\n"


def flies(summary: dict) -> bool:
    """Whether a flight is good enough to keep its poles: no divergence, e_max within the paper's
    Fig. 1 e_m (Fig. 3's own e_m, ten times tighter, asks for more than the issue does)."""
    return not summary["diverged"] and all(e <= m for e, m in zip(summary["e_max_deg"],
                                                                  FIG_REFERENCE["fig1"]["e_max_deg"]))


def grounded(summary: dict) -> bool:
    """Whether a flight ended with the aircraft on the ground: the maneuver's path, not the law's tracking."""
    return summary["diverged"] and summary["reason"] == DEPARTURE_REASONS[GROUND_CONTACT]


def _shortfall(summary: dict) -> tuple:
    """How far a flight is from :func:`flies`: a divergence first, then its worst e_max over e_m."""
    return (summary["diverged"], max(e / m for e, m in zip(summary["e_max_deg"], FIG_REFERENCE["fig1"]["e_max_deg"])))


class SizedManeuver(NamedTuple):
    """One maneuver the onboarding sized: its command poles' factor on the paper's, its pitch
    target's factor on the paper's (below 1 where the elevator could not hold it), the summary of
    the flight that sized it, and whether the ground ended the search before a flight flew it."""

    pole_scale: float
    pitch_scale: float
    flight: dict
    ground_cut: bool = False

    def text(self) -> str:
        """``poles x S`` and, where it was made smaller, ``pitch target x P``."""
        pitch = f", pitch target x {self.pitch_scale:.3g}" if self.pitch_scale != 1.0 else ""
        return f"poles x {self.pole_scale:.3g}{pitch}"


class _Attempt(NamedTuple):
    """One sizing flight: how far it is from flying (:func:`_shortfall`), the slowdowns and shrinks
    that made it, its pole scale, its summary."""

    shortfall: tuple
    slowed: int
    shrunk: int
    scale: float
    summary: dict


def size_maneuver(aircraft_dir: Path, kind: str, fc: str, scale: float, name: str, command: str) -> SizedManeuver:
    """Write the aircraft's maneuver ``<kind>-<fc>`` (in :func:`jsbadapt.maneuvers.aircraft_maneuver_dir`)
    with the poles x ``scale``; fly it on JSBSim with ``jsbadapt fly``'s default law from its
    default start, the law a user flies it with; while it does not :func:`flies`, slow the poles by
    :data:`SLOWER` (at most :data:`SLOWDOWNS` times); where none of those flies and the nearest held
    its elevator at its travel (:func:`elevator_held`), shrink the pitch target by :data:`SMALLER`
    at that flight's poles while the elevator is still held there (at most :data:`SHRINKS` times);
    never past a ground contact (a slower roll holds the pull longer: the path only dives further).
    Keeps the first that flies, else the nearest to it (:func:`_shortfall`)."""
    from .case import law_for
    from .runner import Case, fly
    path = maneuvers.aircraft_maneuver_dir(aircraft_dir) / f"{kind}-{fc}.toml"
    law = law_for(str(aircraft_dir), False)
    tried = []
    slowed, shrunk = 0, 0
    while True:
        path.write_text(maneuver_text(kind, fc, scale, name, command, slowed, shrunk))
        _, summary = fly(Case(aircraft=str(aircraft_dir), fc=fc, maneuver=str(path), law=law))
        tried.append(_Attempt(_shortfall(summary), slowed, shrunk, scale, summary))
        if flies(summary) or grounded(summary):
            break
        if slowed < SLOWDOWNS and not shrunk:
            scale, slowed = scale * SLOWER, slowed + 1
            continue
        if shrunk:
            held = elevator_held(summary)
        else:                       # the slowing is spent: shrink at the poles of its nearest flight
            nearest = min(tried, key=lambda t: t.shortfall)
            held, slowed, scale = elevator_held(nearest.summary), nearest.slowed, nearest.scale
        if shrunk >= SHRINKS or not held:
            break
        shrunk += 1
    kept = min(tried, key=lambda t: t.shortfall)
    path.write_text(maneuver_text(kind, fc, kept.scale, name, command, kept.slowed, kept.shrunk))
    return SizedManeuver(kept.scale, SMALLER ** kept.shrunk, kept.summary, grounded(tried[-1].summary))


def elevator_held(summary: dict) -> bool:
    """Whether the flight's elevator sat at a position limit in more than
    :data:`ELEVATOR_HELD_SHARE` of the steps."""
    saturation = summary.get("saturation")
    return bool(saturation) and saturation["position"][SURFACE_AXES.index("pitch")] > ELEVATOR_HELD_SHARE


def trim_nearest(ac, fc: str, mach: float):
    """An evaluator trimmed at ``fc`` or, where the aircraft cannot trim there, at the nearest Mach it
    can at that altitude: (evaluator, mach, why the asked one failed or "")."""
    try:
        return JSBSimEvaluator(ac, fc), mach, ""
    except TrimError as exc:
        why = str(exc)
    steps = int(round(MACH_SEARCH / MACH_STEP))
    for k in range(1, steps + 1):
        for m in (mach - k * MACH_STEP, mach + k * MACH_STEP):
            if m <= 0.05:
                continue
            moved = replace(ac, flight_conditions={**ac.flight_conditions,
                                                   fc: replace(ac.flight_conditions[fc], mach=round(m, 4))})
            try:
                return JSBSimEvaluator(moved, fc), round(m, 4), why
            except TrimError:
                continue
    raise TrimError(f"{why}; nor at any Mach within {MACH_SEARCH:g} of {mach:g}")


def _identified(ac, fc: str, mach: float, out: Path, name: str, command: str, n_samples: int, seed: int):
    """Trim ``ac`` at ``fc`` (:func:`trim_nearest`), identify its Eq. 28 set and save it as
    ``out/<fc>.toml``: (set, Mach trimmed at, why the asked Mach failed or ""); TrimError where it trims nowhere."""
    ev, got, why = trim_nearest(ac, fc, mach)
    ps = identify(ev, n_samples, seed)
    params_mod.save(ps, out / f"{fc}.toml",
                    f"Eq. 28 parameters of {name} at {fc}, identified from JSBSim by\n  {command}\n"
                    f"({n_samples} samples, seed {seed}); [trim] holds the deflections at trim: the model's "
                    "u is measured from them.")
    return ps, got, why


def _signed(r: ModelReading, out: Path, name: str, trimmed: dict, command: str, notes: dict, sets: dict, say):
    """``[control_signs]`` from the sets, written with the rest of ``aircraft.toml``; the aircraft loaded."""
    signs, why = control_signs(sets)
    if signs is None:
        say(f"  no [control_signs]: {why}")
    elif why:
        say(f"  [control_signs] without a cross derivative's sign: {why}")
    (out / "aircraft.toml").write_text(aircraft_text(r, name, trimmed, command, signs, notes, sets))
    return signs, load_aircraft(str(out))


def tune_command_filter(out: Path, budget_s: float, command: str, say=print):
    """The constraint-aware law's gains searched on the aircraft's maneuvers (:func:`jsbadapt.tuning.search`
    for ``budget_s`` s), appended to ``out/aircraft.toml`` as its ``[command_filtered_law]`` where the
    best flies every case; returns the :class:`~jsbadapt.tuning.Search`."""
    from . import tuning
    cases = tuning.onboarded_cases(out)
    say(f"  constraint-aware law: searching its gains for {budget_s:g} s over {len(cases)} cases "
        "(its maneuvers at 1 kHz and 100 Hz, fig1 in turbulence at a tenth, from the paper's 10 %)")
    result = tuning.search(str(out), cases, budget_s=budget_s)
    if result.best.complete and math.isfinite(result.best.score):
        with open(out / "aircraft.toml", "a") as f:
            f.write(tuning.table_text(result, command))
        say(f"    [command_filtered_law]: {tuning.described(result.best)} (the start's: "
            f"{tuning.described(result.start)}), {result.configs} configurations in {result.elapsed_s:.0f} s")
    else:
        say(f"    no [command_filtered_law] written: none of {result.configs} configurations flew every case "
            f"(the best {tuning.described(result.best)})")
    return result


def onboard(model: str, out: Path, conditions=None, n_samples: int = 3000, seed: int = 0, rate_limits=None,
            name: str | None = None, command: str = "jsbadapt onboard", say=print, shown: Path | None = None,
            tune_budget_s: float | None = None) -> dict:
    """Write the aircraft folder ``out`` for ``model`` (see the module's docstring; ``shown``: the folder
    as the user names it, when ``out`` is a temporary one; ``tune_budget_s``: where given, the
    constraint-aware law's gains searched for that long, :func:`tune_command_filter`); returns what it found."""
    r = read_model(model, rate_limits)
    name = name or out.name
    conditions = {n: (m, a) for n, m, a in (conditions or PAPER_CONDITIONS)}
    say(f"{r.name}: {r.engines} engine(s); removes FCS channels {', '.join(r.remove_channels)}")
    for s in r.surfaces:
        u = "deg" if s.units == "rad" else "norm"
        f = math.degrees if s.units == "rad" else float
        say(f"  {s.axis:5s} {AXIS_WORDS[s.axis]:8s} " + " ".join(f"{o.prop}x{g:.3g}" for o, g in s.outputs)
            + f"  [{f(s.lower):.3g}, {f(s.upper):.3g}] {u}, rate {f(s.rate_decr):.3g}/{f(s.rate_incr):.3g} {u}/s"
            + ("" if s.rate_source == "the model's" else f" ({s.rate_source})"))
    out.mkdir(parents=True, exist_ok=True)
    (out / "aircraft.toml").write_text(aircraft_text(r, name, conditions, command))
    ac = load_aircraft(str(out))
    sets, notes, trimmed = {}, {}, {}
    for fc, (mach, alt) in conditions.items():
        try:
            sets[fc], got, why = _identified(ac, fc, mach, out, name, command, n_samples, seed)
        except TrimError as exc:
            say(f"  {fc}: not onboarded: {exc}")
            notes[fc] = f"untrimmable: {exc}"
            continue
        if why:
            notes[fc] = f"asked M {mach:g}: {why}; the nearest trimmable is M {got:g}"
            say(f"  {fc}: {why}: trimmed at M {got:g} instead")
        trimmed[fc] = (got, alt)
    if not sets:
        raise InputError(f"{r.name}: trims at none of the conditions " + "; ".join(notes.values()))
    signs, ac = _signed(r, out, name, trimmed, command, notes, sets, say)
    own = maneuvers.aircraft_maneuver_dir(out)
    own.mkdir(exist_ok=True)
    report = {"reading": r, "sets": sets, "signs": signs, "authority": {}, "maneuvers": {}}
    for fc in list(sets):
        grounded_at = []        # the altitudes (ft) where a maneuver met the ground before it flew
        while True:
            ps = sets[fc]
            q = ps.identification["equations"]
            auth = authority(ps, ac)
            report["authority"][fc] = auth
            say(f"  {fc}: M {ps.fc.mach:g}, {ps.fc.altitude_ft:g} ft: V {ps.fc.V_fps:.0f} ft/s, alpha0 "
                f"{ps.fc.alpha0_deg:.2f} deg, throttle {ps.throttle:.2f}; R^2 "
                + " ".join(f"{eq} {v['R2']:.4f}" for eq, v in q.items())
                + f"; full-aileron p {math.degrees(auth['p_full_rad_s']):.0f} deg/s, elevator qdot "
                  f"{math.degrees(auth['qdot_full_rad_s2']):.0f} deg/s^2")
            landed = []
            for kind in FIG_TARGETS:
                sized = size_maneuver(out, kind, fc, pole_scale(auth, FIG_TARGETS[kind][1]), name, command)
                report["maneuvers"][(kind, fc)] = sized
                flown = sized.flight
                e = "{reason} at {diverged_at_s:.1f} s".format(**flown) if flown["diverged"] else \
                    "e_max " + ", ".join(f"{v:.3g}" for v in flown["e_max_deg"]) + " deg"
                ground = "; a slower one met the ground" if sized.ground_cut and not flown["diverged"] else ""
                say(f"    {kind}-{fc}.toml: {sized.text()}: {e}{ground}")
                if sized.ground_cut:
                    landed.append(kind)
            mach, alt = trimmed[fc]
            if not landed or alt + CLIMB_FT > CLIMB_MAX_FT:
                break
            # a test point higher, as a flight-test engineer would fly it: the same Mach, thinner air
            # (a smaller load factor at the pull's angle of attack) and more height to the ground
            asked = conditions[fc][0]
            why = (f"at {alt:g} ft {' and '.join(landed)} met the ground before a pole speed flew it within "
                   "the paper's e_m (the maneuver's path: its pull held through a slow roll)")
            say(f"  {fc}: {why}: trimmed {CLIMB_FT:g} ft higher")
            kept_air = ac.flight_conditions[fc].turbulence_height_ft is not None     # a model that reads altitude
            higher = replace(ac.flight_conditions[fc], mach=asked, altitude_ft=alt + CLIMB_FT,
                             terrain_elevation_ft=terrain_below_ft(alt + CLIMB_FT),
                             turbulence_height_ft=alt + CLIMB_FT if kept_air else None)
            try:
                sets[fc], got, moved = _identified(replace(ac, flight_conditions={**ac.flight_conditions, fc: higher}),
                                                   fc, asked, out, name, command, n_samples, seed)
            except TrimError as exc:
                say(f"  {fc}: not at {alt + CLIMB_FT:g} ft either: {exc}")
                break
            trimmed[fc] = (got, alt + CLIMB_FT)
            grounded_at.append(f"{alt:g}")
            notes[fc] = "; ".join([f"asked M {asked:g} at {conditions[fc][1]:g} ft: {' and '.join(landed)} met the "
                                   f"ground at {' and '.join(grounded_at)} ft before a pole speed flew it within the "
                                   f"paper's e_m (its pull held through a slow roll): trimmed at {alt + CLIMB_FT:g} ft"]
                                  + ([f"there {moved}; the nearest trimmable is M {got:g}"] if moved else []))
            signs, ac = _signed(r, out, name, trimmed, command, notes, sets, say)
            report["signs"] = signs
    if tune_budget_s is not None:
        report["command_filter"] = tune_command_filter(out, tune_budget_s, command, say)
    written = maneuvers.aircraft_maneuvers(out).values()
    say(f"wrote {shown or out}/aircraft.toml, " + ", ".join(f"{fc}.toml" for fc in sets) + f", {own.name}/"
        + ", ".join(p.name for p in written))
    return report
