"""The JSBSim aircraft with its fly-by-wire replaced by direct surface actuators.

The stock F-16's FCS cannot take direct commands (``fcs/fbw-override`` leaves the roll-rate PID
in the aileron path, the yaw damper always adds, and the aileron passes a Mach-scheduled gain).
This module derives, at run time, an aircraft file from the installed stock model whose Roll,
Pitch and Yaw channels are replaced by one channel of three rate- and position-limited
``actuator`` components. Their inputs are the law's commands in rad plus the stock normalised
commands the JSBSim trim moves; their outputs are the positions the aerodynamics reads.

The derived file is written to a cache folder (never committed), keyed by a hash of the stock
file and the aircraft data, so identification and the JSBSim plant share one aircraft.
"""

from __future__ import annotations

import contextlib
import ctypes
import hashlib
import math
import functools
import os
import re
import shutil
import sys
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

# JSBSim prints a banner and progress to stdout unless told otherwise before its first executive
os.environ.setdefault("JSBSIM_DEBUG", "0")

import jsbsim  # noqa: E402

from .aircraft import Aircraft, FlightConditionSpec
from .errors import InputError, TrimError

GENERATOR_VERSION = "2"   # 2: the model folder copied whole (engine, autopilot files)
CHANNEL_NAME = "jsbadapt pass-through"


def cache_root() -> Path:
    base = os.environ.get("JSBADAPT_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "jsbadapt")
    return Path(base)


def stock_root() -> Path:
    return Path(jsbsim.get_default_root_dir())


def _source_model_file(ac: Aircraft) -> Path:
    base = ac.model_dir if ac.model_dir is not None else stock_root() / "aircraft" / ac.jsbsim_model
    path = base / f"{ac.jsbsim_model}.xml"
    if not path.is_file():
        raise InputError(f"aircraft {ac.name!r}: JSBSim model file {path} not found")
    return path


# what raising the air (air_raised) moves besides the turbulence: the altitude above sea level, and
# the atmosphere's sea-level values and the ratios to them
RAISE_MOVES = ("position/h-sl-ft", "position/h-sl-meters", "atmosphere/delta", "atmosphere/sigma",
               "atmosphere/theta", "atmosphere/P-sl-psf", "atmosphere/T-sl-R", "atmosphere/rho-sl-slugs_ft3",
               "atmosphere/a-sl-fps")
_RAISE_MOVES = re.compile(r"(?<![\w/-])(" + "|".join(map(re.escape, RAISE_MOVES)) + r")(?![\w/-])")
# the highest altitude the air is raised to (ft): the tropopause's 36,089 ft, whose lapse rate a
# raised air keeps, less room for a maneuver's climb (paper-fig3 climbs 2,500 ft)
AIR_RAISED_CEILING_FT = 30000.0


def _model_files(model_file: Path) -> list[Path]:
    """The model file and the engine and system files it names that exist (its own folder's, then
    JSBSim's), each once (the Concorde names its engine four times)."""
    root = ET.parse(model_file).getroot()
    here, stock = model_file.parent, stock_root()
    found = [model_file]
    for tag, places in (("engine", (here / "Engines", here / "engine", stock / "engine")),
                        ("system", (here / "Systems", here, stock / "systems"))):
        for el in root.iter(tag):
            name = el.get("file")
            if name:
                found += [p for p in (d / f"{name}.xml" for d in places) if p.is_file()][:1]
    return list(dict.fromkeys(found))


@functools.lru_cache(maxsize=64)
def _altitude_readers(model_file: str, mtime_ns: int) -> tuple[str, ...]:
    readers = []
    for path in _model_files(Path(model_file)):
        try:
            root = ET.parse(path).getroot()     # its comments dropped: a property named there is read by nothing
        except ET.ParseError:
            continue
        read = [el for part in root if part.tag != "output" for el in part.iter()]     # outputs log, not read
        props = sorted({m for el in read for text in (el.text or "", *el.attrib.values())
                        for m in _RAISE_MOVES.findall(text)})
        readers += [f"{path.name} reads {p}" for p in props]
    return tuple(readers)


def altitude_readers(model_file: Path) -> tuple[str, ...]:
    """What of a JSBSim model (its file ``model_file``, its engines and systems; outputs and
    comments aside) reads a property of :data:`RAISE_MOVES`, each as ``"<file> reads <property>"``:
    such a model would meet other air or thrust, or another altitude, in an air raised for its
    turbulence (none of the F-16, F-15, A-4, T-38, F-80C, Concorde, F-4N, Global 5000, A320 does;
    the F-22's model reads ``position/h-sl-ft``)."""
    return _altitude_readers(str(model_file), model_file.stat().st_mtime_ns)


def _sub(parent: ET.Element, tag: str, text: str | None = None, **attrib) -> ET.Element:
    el = ET.SubElement(parent, tag, attrib)
    if text is not None:
        el.text = text
    return el


def _passthrough_channel(ac: Aircraft, rate_limited: bool) -> ET.Element:
    channel = ET.Element("channel", name=CHANNEL_NAME)
    for s in ac.surfaces:
        u = s.units
        summer = ET.Element("summer", name=f"jsbadapt/{s.name}-demand-{u}")
        _sub(summer, "input", s.command_property)
        for i, (prop, scale) in enumerate(s.trim_inputs):
            gain = _sub(channel, "pure_gain", name=f"jsbadapt/{s.name}-trim-{i}-{u}")
            _sub(gain, "input", prop)
            _sub(gain, "gain", repr(scale))
            _sub(summer, "input", f"jsbadapt/{s.name}-trim-{i}-{u}")
        channel.append(summer)
        act = _sub(channel, "actuator", name=f"jsbadapt/{s.name}-actuator")
        _sub(act, "input", f"jsbadapt/{s.name}-demand-{u}")
        if rate_limited:
            # numbers: JSBSim 1.3's actuator reads <rate_limit> as a value, not a property
            if s.rate_decr == s.rate_incr:
                _sub(act, "rate_limit", repr(s.rate_incr))
            else:
                _sub(act, "rate_limit", repr(s.rate_incr), sense="incr")
                _sub(act, "rate_limit", repr(s.rate_decr), sense="decr")
        clip = _sub(act, "clipto")
        _sub(clip, "min", repr(s.lower))
        _sub(clip, "max", repr(s.upper))
        _sub(act, "output", s.position_property)
        if s.position_property not in (p for p, _ in s.outputs):
            for i, (prop, g) in enumerate(s.outputs):
                out = _sub(channel, "pure_gain", name=f"jsbadapt/{s.name}-output-{i}")
                _sub(out, "input", s.position_property)
                _sub(out, "gain", repr(g))
                _sub(out, "output", prop)
    for prop, source in ac.derived_properties.items():
        if isinstance(source, tuple):
            gain = _sub(channel, "pure_gain", name=prop)
            _sub(gain, "input", source[0])
            _sub(gain, "gain", repr(source[1]))
    return channel


def system_file(model_file: Path, name: str) -> Path | None:
    """Where JSBSim finds a model's ``<system file="name">``: its own Systems/ folder, else the stock systems/."""
    for folder in (model_file.parent / "Systems", stock_root() / "systems"):
        path = folder / f"{name}.xml"
        if path.is_file():
            return path
    return None


def fcs_parts(root: ET.Element, model_file: Path) -> list[tuple[ET.Element, ET.Element]]:
    """The model's FCS, where its channels live: (the element in the model, the element holding the
    channels) for its ``<flight_control>`` and each ``<system>``, inline or in a file (parsed)."""
    parts = []
    for el in root:
        if el.tag == "flight_control" or (el.tag == "system" and not el.get("file")):
            parts.append((el, el))
        elif el.tag == "system":
            path = system_file(model_file, el.get("file"))
            if path is not None:
                parts.append((el, ET.parse(path).getroot()))
    return parts


def derived_xml(ac: Aircraft, rate_limited: bool = True) -> str:
    """The pass-through aircraft file for ``ac``, as text.

    ``rate_limited=False`` leaves the actuators position-limited only: identification evaluates
    states with ``run_ic()``, over which a rate-limited actuator moves a single step.
    """
    source = _source_model_file(ac)
    root = ET.parse(source).getroot()
    parts = fcs_parts(root, source)
    present = {ch.get("name") for _, holder in parts for ch in holder.findall("channel")}
    missing = [n for n in ac.remove_channels if n not in present]
    if missing:
        raise InputError(f"aircraft {ac.name!r}: no FCS channel {missing[0]!r} to remove")
    for el, holder in parts:
        removed = [ch for ch in holder.findall("channel") if ch.get("name") in ac.remove_channels]
        for ch in removed:
            holder.remove(ch)
        if removed and holder is not el:      # a system file: inlined in its place, less those channels
            index = list(root).index(el)
            root.remove(el)
            root.insert(index, holder)
    # the stock model's own logging (the Global 5000's CSV at 60 Hz) and sockets (the 737's TCP and
    # UDP ports): a flight writes only the outputs it asks for and opens no port
    for el in [el for el in root if el.tag in ("input", "output")]:
        root.remove(el)
    fc = root.find("flight_control")
    if fc is None:
        fc = ET.SubElement(root, "flight_control", name=CHANNEL_NAME)
    # a number in [derived_properties] is a constant the aerodynamics reads; where the model declares
    # the property already (the Concorde's fcs/aileron-surface), its declaration takes the value: a
    # second one JSBSim ignores, its value with it ("already defined ... will not be overridden")
    existing = {(el.text or "").strip(): el for holder in [fc] + [h for _, h in parts] for el in holder
                if el.tag == "property"}
    position = sum(1 for el in fc if el.tag == "property")
    declared = [(p, v) for p, v in ac.derived_properties.items() if not isinstance(v, tuple)]
    for name, value in reversed(declared):
        if name in existing:
            existing[name].set("value", repr(value))
            continue
        prop = ET.Element("property", value=repr(value))
        prop.text = name
        fc.insert(position, prop)
    fc.append(_passthrough_channel(ac, rate_limited))
    root.set("name", f"{root.get('name', ac.name)} (jsbadapt pass-through)")
    return ET.tostring(root, encoding="unicode")


def derived_model(ac: Aircraft, rate_limited: bool = True) -> tuple[Path, str]:
    """Write (once) the pass-through aircraft and return (aircraft path, model name)."""
    body = derived_xml(ac, rate_limited)
    text = '<?xml version="1.0"?>\n' + body
    digest = hashlib.sha256((GENERATOR_VERSION + body).encode()).hexdigest()[:12]
    model = f"{ac.jsbsim_model}-jsbadapt-{digest}"
    folder = cache_root() / "aircraft" / model
    target = folder / f"{model}.xml"
    try:
        cached = target.read_text()
    except (OSError, UnicodeDecodeError):
        cached = None
    if cached != text:     # missing, or damaged (a truncated write, a hand edit): written again
        folder.mkdir(parents=True, exist_ok=True)
        # the model's <system file=...>, engine and autopilot files resolve against its own folder
        source = _source_model_file(ac)
        for entry in source.parent.iterdir():
            if entry.is_dir():
                shutil.copytree(entry, folder / entry.name, dirs_exist_ok=True)
            elif entry.suffix == ".xml" and entry != source:
                shutil.copy2(entry, folder / entry.name)
        # several batch workers may race here: write aside, then rename atomically
        fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp")
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, target)
    return folder.parent, model


@contextlib.contextmanager
def captured_stdout():
    """Collect what C++ code writes to file descriptor 1 (JSBSim's trim reports) into a list."""
    lines: list[str] = []
    libc = ctypes.CDLL(None)
    sys.stdout.flush()
    libc.fflush(None)
    saved = os.dup(1)
    with tempfile.TemporaryFile(mode="w+") as tmp:
        os.dup2(tmp.fileno(), 1)
        try:
            yield lines
        finally:
            libc.fflush(None)
            os.dup2(saved, 1)
            os.close(saved)
            tmp.seek(0)
            lines.extend(line.strip() for line in tmp.read().splitlines() if line.strip())


def new_fdm(ac: Aircraft, dt_s: float, rate_limited: bool = True,
            output_directive: Path | None = None) -> jsbsim.FGFDMExec:
    """A JSBSim executive with the pass-through aircraft loaded, stepping at ``dt_s``, with the
    output directives file ``output_directive`` if given (JSBSim reads it only before the model)."""
    aircraft_path, model = derived_model(ac, rate_limited)
    root = stock_root()
    fdm = jsbsim.FGFDMExec(str(root), None)
    fdm.set_debug_level(0)
    fdm.set_aircraft_path(str(aircraft_path))
    fdm.set_engine_path(str(root / "engine"))
    fdm.set_systems_path(str(root / "systems"))
    # before loading: FCS components (the actuators' rate limits) take the step they are built with
    fdm.set_dt(dt_s)
    if output_directive is not None and not fdm.set_output_directive(str(output_directive)):
        raise InputError(f"JSBSim could not read the output directives {output_directive}")
    try:
        loaded = fdm.load_model(model)
    except Exception as exc:      # JSBSim's own errors (a property no component writes any more)
        raise InputError(f"aircraft {ac.name!r}: JSBSim could not load the pass-through model: "
                         f"{' '.join(str(exc).split())}") from None
    if not loaded:
        raise InputError(f"aircraft {ac.name!r}: JSBSim could not load the pass-through model")
    for prop, value in ac.initial_properties.items():
        fdm[prop] = float(value)
    return fdm


def _check_raise(ac: Aircraft, fc: FlightConditionSpec) -> None:
    """An :class:`InputError` where raising ``fc``'s air would change more than its turbulence."""
    where = f"aircraft {ac.name!r} at {fc.name}"
    top = max(fc.altitude_ft, fc.altitude_ft + fc.air_raised_ft)
    if top > AIR_RAISED_CEILING_FT:
        raise InputError(f"{where}: its turbulence at {fc.turbulence_at_ft:g} ft above the ground needs its air "
                         f"moved to {fc.altitude_ft + fc.air_raised_ft:g} ft, and the air moves only within the "
                         f"troposphere, with room for the maneuver's climb (to {AIR_RAISED_CEILING_FT:g} ft); set "
                         f"turbulence_height_ft to at most {AIR_RAISED_CEILING_FT:g} ft")
    readers = altitude_readers(_source_model_file(ac))
    if readers:
        raise InputError(f"{where}: its model {readers[0]}"
                         + (f" (and {len(readers) - 1} more)" if len(readers) > 1 else "")
                         + f", which raising its air {fc.air_raised_ft:g} ft for the turbulence of its height above "
                         f"the ground would move; set turbulence_height_ft = {fc.altitude_ft:g} in "
                         f"[flight_condition.{fc.name}] (the turbulence of its altitude above sea level, as JSBSim "
                         "computes it)")


def _initialise(fdm: jsbsim.FGFDMExec, ac: Aircraft, fc: FlightConditionSpec) -> None:
    """JSBSim's run_ic, its failures as the aircraft's errors."""
    try:
        initialised = fdm.run_ic()
    except Exception as exc:      # JSBSim's own errors: the model itself is broken, wherever it flies
        raise InputError(f"aircraft {ac.name!r}: JSBSim fails to initialise the model: {' '.join(str(exc).split())}") \
            from None
    if not initialised:
        raise TrimError(f"JSBSim could not initialise {ac.name} at {fc.name} (M {fc.mach}, {fc.altitude_ft:g} ft)")


def air_raised(fdm: jsbsim.FGFDMExec, raise_ft: float, mach: float, initialise) -> None:
    """Move the aircraft, initialised at its condition's altitude, up by ``raise_ft`` (ft) and the
    atmosphere with it: JSBSim's delta-T and sea-level pressure are set so
    that the air there has the temperature and pressure (so the density and speed of sound) it had
    below, each to 1e-6 of itself, and the aircraft its ``mach`` in it (``initialise``, the caller's
    run_ic, applies them).

    A condition over lowered terrain (``terrain_elevation_ft`` < 0, sea-level air flown clear of
    the stock runway) is flown so, over terrain at sea level: JSBSim computes MIL-F-8785C
    turbulence at the altitude above sea level (``FGWinds::Turbulence(AltitudeASL)``, clipped at 10
    ft), not above the ground, so sea-level air over lowered terrain met the turbulence of 10 ft
    above the ground (scale lengths 10 and 75 ft: 3.6 times the 10 ms jumps of the same air 2000
    ft up) while the aircraft flew 2000 ft above it. Raised, the turbulence is that of the height
    the aircraft flies above the ground."""
    T0, P0 = fdm["atmosphere/T-R"], fdm["atmosphere/P-psf"]
    fdm["ic/h-sl-ft"] = fdm["ic/h-sl-ft"] + raise_ft
    initialise()
    for _ in range(4):      # the geopotential altitude and the pressure's lapse: a few fixed-point steps
        T, P = fdm["atmosphere/T-R"], fdm["atmosphere/P-psf"]
        if abs(T - T0) <= 1e-6 * T0 and abs(P - P0) <= 1e-6 * P0:
            return
        fdm["atmosphere/delta-T"] = fdm["atmosphere/delta-T"] + T0 - T
        fdm["atmosphere/P-sl-psf"] = fdm["atmosphere/P-sl-psf"] * P0 / P
        fdm["ic/mach"] = mach       # the airspeed of that Mach in the air as it is now
        initialise()
    raise TrimError(f"cannot raise the air by {raise_ft:g} ft: its temperature {T:.4f} R against {T0:.4f}, "
                    f"its pressure {P:.4f} psf against {P0:.4f}")


def trim_level(fdm: jsbsim.FGFDMExec, ac: Aircraft, fc: FlightConditionSpec) -> dict:
    """Trim in straight and level flight at ``fc``; move the trim deflections to the law's commands.
    The aircraft and its air are raised (:func:`air_raised`) by ``fc.air_raised_ft`` and the
    terrain with them: JSBSim's altitude above sea level, at which it computes the turbulence, is
    then the turbulence's height (the aircraft's above the ground, unless ``turbulence_height_ft``
    says another), in the air of the condition's altitude, as high above the ground as the
    condition puts it (``position/h-sl-ft`` reads the altitude raised).

    Returns the trim: ``V_fps``, ``alpha_rad``, ``theta_rad``, ``throttle`` (engine 0's: JSBSim's
    trim moves every engine's throttle together) and ``u0_rad`` (the roll, yaw and pitch surfaces'
    positions at trim, in their units: rad, or normalised).
    """
    fdm["ic/terrain-elevation-ft"] = fc.terrain_elevation_ft + fc.air_raised_ft
    fdm["ic/h-sl-ft"] = fc.altitude_ft
    fdm["ic/mach"] = fc.mach
    fdm["ic/gamma-deg"] = 0.0
    fdm["ic/psi-true-deg"] = 0.0
    fdm["ic/phi-deg"] = 0.0
    fdm["ic/beta-deg"] = 0.0
    for s in ac.surfaces:
        fdm[s.command_property] = 0.0
    _initialise(fdm, ac, fc)
    if fc.air_raised_ft != 0.0:
        _check_raise(ac, fc)
        air_raised(fdm, fc.air_raised_ft, fc.mach, lambda: _initialise(fdm, ac, fc))
    fdm["propulsion/set-running"] = -1
    with captured_stdout() as report:
        try:
            fdm["simulation/do_simple_trim"] = 1
            failed = None
        except RuntimeError as exc:
            failed = str(exc).strip() or "JSBSim trim failed"
    if failed:
        why = "; ".join(line for line in report if "Sorry" in line or "trim" in line.lower()) or failed
        raise TrimError(f"cannot trim {ac.name} in level flight at {fc.name} (M {fc.mach:g}, "
                        f"{fc.altitude_ft:g} ft): {why}")
    u0 = []
    for s in ac.surfaces:
        pos = fdm[s.position_property]
        if not s.lower * 0.999 < pos < s.upper * 0.999:
            shown = f"{math.degrees(pos):.1f} deg" if s.units == "rad" else f"{pos:.3f} normalised"
            raise TrimError(f"cannot trim {ac.name} at {fc.name}: {s.name} at its limit ({shown})")
        u0.append(pos)
        for prop, _ in s.trim_inputs:
            fdm[prop] = 0.0
        fdm[s.command_property] = pos
    trim = {
        "V_fps": fdm["velocities/vt-fps"],
        "alpha_rad": fdm["aero/alpha-rad"],
        "theta_rad": fdm["attitude/theta-rad"],
        "throttle": fdm["fcs/throttle-cmd-norm"],
        "u0_rad": tuple(u0),
    }
    return trim
