"""The JSBSim aircraft as a plant: the law as an external controller stepping the FDM.

The aircraft is the pass-through derived from the aircraft's folder (:mod:`jsbadapt.passthrough`):
every fly-by-wire path removed, the law's deflections reaching the aerodynamics through
actuators with the aircraft's position and rate limits. The plant trims in level flight at the
flight condition, then each step of the law reads ``x = (p, q, r, alpha, beta, phi, theta)``,
takes ``u = (da, dr, de)`` (from trim, in the surfaces' units: rad, or normalised), runs an
autothrottle on every engine that holds the trim speed, and
advances the FDM over the law's step: JSBSim runs at its own rate ``fdm_rate_hz`` (1 kHz by
default), a whole multiple of the law's, and the law's command is held between its samples
(a zero-order hold, as a flight computer's output is), the actuators moving towards it at their
rate limits each FDM step.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from .aircraft import Aircraft
from .errors import InputError
from .params import Known, known
from .passthrough import new_fdm, trim_level
from .record import READ_SURFACES, READ_V, READ_X

# MIL-F-8785C turbulence as JSBSim models it (atmosphere/turb-type 3, Dryden): wind at 20 ft
# (below 1,000 ft) and the probability-of-exceedance index of the intensity (above 2,000 ft)
TURBULENCE = {"light": (25.3, 3), "moderate": (50.6, 4), "severe": (75.9, 6)}
FDM_RATE_HZ = 1000.0
# JSBSim's 1-cosine gust (FGWinds), its frame 3: the direction is in local north, east, down axes
COSINE_GUST = "atmosphere/cosine-gust/"
GUST_FRAME_LOCAL = 3


def write_property(fdm, prop: str, value: float) -> None:
    """Set JSBSim's ``prop``, which must exist: setting a misspelt name creates a new property that
    nothing reads (the milspec turbulence's wind at 20 ft was set so, and sea-level air was calm)."""
    if not fdm.get_property_manager().hasNode(prop):
        raise RuntimeError(f"JSBSim has no property {prop!r}")
    fdm[prop] = value


def fdm_rate_for(rate_hz: float, fdm_rate_hz: float | None = None) -> float:
    """JSBSim's rate for a law sampled at ``rate_hz``: ``fdm_rate_hz`` when given (it must be a whole
    multiple of the law's rate, so that every sample falls on an FDM step), else the smallest whole
    multiple of the law's rate at or above :data:`FDM_RATE_HZ` (1 kHz: 1 kHz for 100 Hz, 1080 Hz for
    120 Hz; the law's rate itself from 1 kHz up)."""
    if fdm_rate_hz is None:
        return rate_hz * max(1, math.ceil(FDM_RATE_HZ / rate_hz - 1e-9))
    if not (math.isfinite(fdm_rate_hz) and fdm_rate_hz > 0):
        raise InputError(f"the FDM rate must be a positive number of Hz, got {fdm_rate_hz!r}")
    ratio = fdm_rate_hz / rate_hz
    if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-6:
        raise InputError(f"the FDM rate ({fdm_rate_hz:g} Hz) must be a whole multiple of the law's rate "
                         f"({rate_hz:g} Hz)")
    return float(fdm_rate_hz)


class Gust:
    """A discrete 1-cosine gust (JSBSim's own): ``magnitude_fps`` along ``direction_ned`` (north,
    east, down; any length, normalised), starting ``start_s`` after the trim, rising over
    ``rise_s``, steady over ``steady_s``, falling over ``fall_s``."""

    def __init__(self, magnitude_fps: float, direction_ned=(0.0, 1.0, 0.0), start_s: float = 1.0,
                 rise_s: float = 0.5, steady_s: float = 0.0, fall_s: float = 0.5) -> None:
        d = np.asarray(direction_ned, float)
        vals = (magnitude_fps, start_s, rise_s, steady_s, fall_s)
        if d.shape != (3,) or not np.all(np.isfinite(d)) or not np.linalg.norm(d) > 0:
            raise InputError(f"gust direction: three finite numbers north,east,down, not all zero, got {direction_ned!r}")
        if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in vals) or min(vals[1:]) < 0 \
                or rise_s + fall_s <= 0:
            raise InputError("gust: a finite magnitude, start and durations >= 0, rise + fall > 0")
        self.magnitude_fps, self.direction_ned = float(magnitude_fps), d / np.linalg.norm(d)
        self.start_s, self.rise_s, self.steady_s, self.fall_s = float(start_s), float(rise_s), float(steady_s), float(fall_s)

    def arm(self, fdm) -> None:
        """Write the gust's shape into JSBSim (it starts when :meth:`fire` sets ``start``)."""
        for name, value in (("startup-duration-sec", self.rise_s), ("steady-duration-sec", self.steady_s),
                            ("end-duration-sec", self.fall_s), ("magnitude-ft_sec", self.magnitude_fps),
                            ("frame", GUST_FRAME_LOCAL), ("X-velocity-ft_sec", self.direction_ned[0]),
                            ("Y-velocity-ft_sec", self.direction_ned[1]), ("Z-velocity-ft_sec", self.direction_ned[2])):
            write_property(fdm, COSINE_GUST + name, float(value))

    @staticmethod
    def fire(fdm) -> None:
        write_property(fdm, COSINE_GUST + "start", 1.0)

# what an engineer looks at beside the law's state, logged by the plant at every step of the law
FLIGHT_CHANNELS = (("lat_deg", "position/lat-geod-deg"), ("lon_deg", "position/long-gc-deg"),
                   ("h_ft", "position/h-sl-ft"), ("psi_deg", "attitude/psi-deg"), ("mach", "velocities/mach"),
                   ("nz_g", "accelerations/Nz"))


def flightgear_directive(host: str, port: int, rate_hz: float, folder: Path) -> Path:
    """An output directives file for JSBSim's own FlightGear output (its net FDM packet, protocol
    version 24, over UDP to ``host:port`` at ``rate_hz``, its time field the simulation's in ms),
    written into ``folder``."""
    path = folder / f"flightgear-{host}-{port}.xml"
    path.write_text(f'<?xml version="1.0"?>\n<output name="{host}" type="FLIGHTGEAR" protocol="UDP" '
                    f'port="{int(port)}" rate="{rate_hz:g}">\n  <time type="simulation" resolution="0.001"/>\n'
                    '</output>\n')
    return path


STATE_PROPERTIES = ("velocities/p-rad_sec", "velocities/q-rad_sec", "velocities/r-rad_sec",
                    "aero/alpha-rad", "aero/beta-rad", "attitude/phi-rad", "attitude/theta-rad")


def reader(getters, phi0: float, terrain_ft: float):
    """A function of no arguments that reads the plant once: the reading (:mod:`jsbadapt.record`'s
    READ_ layout, then :data:`FLIGHT_CHANNELS`) from ``getters`` (20 property nodes' getters: the
    state's, the surfaces' positions, the true airspeed, the flight channels, the ground reaction's
    three body-axis forces), phi unwrapped from ``phi0`` (JSBSim reports it in [-pi, pi], a 360 deg
    roll needs it whole), the height above the ground the altitude less ``terrain_ft``, the
    terrain's elevation (JSBSim's own h-agl-ft agrees to 1e-7 ft and costs five times as much to
    read: its ground callback runs at each read), 0 once the ground pushes on any contact point: a
    long aircraft's nose or wing tip touches with its centre of gravity far above the terrain (the
    Concorde's nose, inverted and 55 deg nose down, with it 92 ft above). The loop reads the plant
    every step: the getters are the closure's cells, no attribute lookups."""
    p, q, r, alpha, beta, phi_wrapped, theta, da, dr, de, V, lat, lon, h, psi, mach, nz, gx, gy, gz = getters
    phi, remainder, turn = phi0, math.remainder, 2.0 * math.pi

    def read() -> tuple:
        nonlocal phi
        phi += remainder(phi_wrapped() - phi, turn)
        h_ft = h()
        clear = h_ft - terrain_ft if gx() == 0.0 and gy() == 0.0 and gz() == 0.0 else 0.0
        return (p(), q(), r(), alpha(), beta(), phi, theta(), da(), dr(), de(), V(), clear, lat(), lon(),
                h_ft, psi(), mach(), nz())
    return read


class Autothrottle:
    """PI speed hold on throttle, about the trim throttle: ``throttle = t0 + kp e + ki int(e)``, e in ft/s.

    The plant updates it at ``RATE_HZ`` (the engine spools in seconds; at the loop's 1 kHz it
    would cost a tenth of a step for nothing)."""

    RATE_HZ = 100.0

    def __init__(self, V_ref_fps: float, throttle0: float, kp: float = 0.02, ki: float = 0.005) -> None:
        self.V_ref, self.t0, self.kp, self.ki = V_ref_fps, throttle0, kp, ki
        self.integral = 0.0

    def __call__(self, V_fps: float, dt: float) -> float:
        err = self.V_ref - V_fps
        cmd = self.t0 + self.kp * err + self.ki * (self.integral + err * dt)
        if 0.0 < cmd < 1.0:          # no wind-up while the throttle is at a stop
            self.integral += err * dt
        return min(max(cmd, 0.0), 1.0)


class JSBSimPlant:
    """A JSBSim pass-through aircraft trimmed at one flight condition, stepped at ``rate_hz`` (the
    law's rate) with JSBSim itself at ``fdm_rate_hz`` (see :func:`fdm_rate_for`); ``gust`` a
    :class:`Gust` or None; ``output_directive`` a JSBSim output directives file (e.g.
    :func:`flightgear_directive`); ``realtime`` paces the flight to the wall clock. Its reading
    ends with :data:`FLIGHT_CHANNELS` (``channels``, their names), which the loop records."""

    name = "jsbsim"
    continuous = False
    channels = tuple(name for name, _ in FLIGHT_CHANNELS)

    def __init__(self, aircraft: Aircraft, fc: str, rate_hz: float = 1000.0, autothrottle: bool = True,
                 mach_scale: float = 1.0, turbulence: str | None = None, turbulence_seed: int = 0,
                 wind_ned_fps=(0.0, 0.0, 0.0), fdm_rate_hz: float | None = None, gust: Gust | None = None,
                 output_directive: Path | None = None, realtime: bool = False) -> None:
        if turbulence is not None and turbulence not in TURBULENCE:
            raise InputError(f"unknown turbulence {turbulence!r} (known: {', '.join(TURBULENCE)})")
        self.turbulence, self.turbulence_seed = turbulence, int(turbulence_seed)
        self.wind_ned_fps = tuple(float(w) for w in wind_ned_fps)
        if len(self.wind_ned_fps) != 3 or not all(math.isfinite(w) for w in self.wind_ned_fps):
            raise InputError(f"wind is three finite numbers (north, east, down) in ft/s, got {wind_ned_fps!r}")
        self.aircraft = aircraft
        self.fc = aircraft.flight_condition(fc)
        if mach_scale != 1.0:
            self.fc = replace(self.fc, mach=self.fc.mach * mach_scale)
        self.rate_hz = rate_hz
        self.fdm_rate_hz = fdm_rate_for(rate_hz, fdm_rate_hz)
        self.fdm_steps = int(round(self.fdm_rate_hz / rate_hz))
        self.gust = gust
        self.use_autothrottle = autothrottle
        self.cmd_props = [s.command_property for s in aircraft.surfaces]
        self.pos_props = [s.position_property for s in aircraft.surfaces]
        # (2, 3) each: lower and upper, decreasing and increasing, in the surfaces' units
        self.limits_rad = aircraft.limits()
        self.rate_limits_rad_s = aircraft.rate_limits()
        self.output_directive = output_directive      # JSBSim's own output (the FlightGear stream)
        self.realtime = realtime                      # advance no faster than the wall clock
        self.fdm = None
        self.trim: dict = {}

    def reset(self) -> np.ndarray:
        """Load and trim a fresh FDM (so runs are reproducible); the trimmed state."""
        self._dt = 1.0 / self.rate_hz
        self.fdm = fdm = new_fdm(self.aircraft, 1.0 / self.fdm_rate_hz, output_directive=self.output_directive)
        self.trim = trim_level(fdm, self.aircraft, self.fc)
        # disturbances start after the trim, from the trimmed state
        for prop, value in zip(("atmosphere/wind-north-fps", "atmosphere/wind-east-fps", "atmosphere/wind-down-fps"),
                               self.wind_ned_fps):
            write_property(fdm, prop, value)
        if self.turbulence:
            w20, severity = TURBULENCE[self.turbulence]
            write_property(fdm, "simulation/randomseed", self.turbulence_seed)
            write_property(fdm, "atmosphere/turb-type", 3)
            write_property(fdm, "atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps", w20)
            write_property(fdm, "atmosphere/turbulence/milspec/severity", severity)
        if self.gust is not None:
            self.gust.arm(fdm)
        self._steps = 0
        # a law's step of one FDM step, no gust and no pacing: the loop's usual step, run() alone
        self._one_run = self.fdm_steps == 1 and self.gust is None and not self.realtime
        self._gust_step = None if self.gust is None else int(round(self.gust.start_s * self.fdm_rate_hz))
        self.trim_u = np.array(self.trim["u0_rad"])
        self._u0 = tuple(float(v) for v in self.trim_u)
        ixx, iyy, izz = (fdm[f"inertia/i{a}{a}-slugs_ft2"] for a in "xyz")
        self.inertia = ((izz - iyy) / ixx, (izz - ixx) / iyy, (iyy - ixx) / izz)
        self.g0 = fdm["accelerations/gravity-ft_sec2"]
        self.autothrottle = Autothrottle(self.trim["V_fps"], self.trim["throttle"]) if self.use_autothrottle else None
        self._known = known(*self.inertia, self.trim["alpha_rad"], self.trim["theta_rad"], self.g0 / self.trim["V_fps"])
        # property nodes: a node's get and set cost a tenth of fdm[name] (the loop runs at 1 kHz)
        node = fdm.get_property_manager().get_node
        self._read = reader([node(p).get_double_value for p in (*STATE_PROPERTIES, *self.pos_props, "velocities/vt-fps",
                                                                *(p for _, p in FLIGHT_CHANNELS),
                                                                *(f"forces/fb{a}-gear-lbs" for a in "xyz"))],
                            fdm["attitude/phi-rad"], fdm["position/terrain-elevation-asl-ft"])
        self._set_da, self._set_dr, self._set_de = (node(p).set_double_value for p in self.cmd_props)
        # every engine: one left at its trim throttle would push the aircraft off its speed asymmetrically
        engines = fdm.get_propulsion().get_num_engines()
        self._set_throttles = [node(f"fcs/throttle-cmd-norm[{i}]").set_double_value for i in range(engines)]
        self._run = fdm.run
        self._step = self._step_closure()
        return self.state()

    def _step_closure(self):
        """:meth:`stepper`'s function, the plant's step a closure: its state (the autothrottle's
        countdown, the last reading) and its callables in cells, no attribute lookups (the loop
        calls it a thousand times a simulated second)."""
        set_da, set_dr, set_de = self._set_da, self._set_dr, self._set_de
        u0_da, u0_dr, u0_de = self._u0
        run = self._run if self._one_run else self._run_steps
        read, autothrottle, set_throttles = self._read, self.autothrottle, self._set_throttles
        every = max(1, int(round(self.rate_hz / Autothrottle.RATE_HZ)))
        throttle_dt = self._dt * every
        countdown, last = 0, read()

        def step(u) -> tuple:
            nonlocal countdown, last
            if u is not None:
                da, dr, de = u.tolist()     # floats: numpy scalars would cost twice as much to add and to set
                set_da(u0_da + da)
                set_dr(u0_dr + dr)
                set_de(u0_de + de)
            if autothrottle is not None:
                countdown -= 1
                if countdown <= 0:
                    countdown = every
                    throttle = autothrottle(last[READ_V], throttle_dt)
                    for set_throttle in set_throttles:
                        set_throttle(throttle)
            run()       # the command holds over the law's step
            # no reading kept beyond the last (the loop records them): an object kept a step would
            # wake the garbage collector every 700 steps, and its full collections (0.1 s) in a long run
            last = read()
            return last
        return step

    def reading(self) -> tuple:
        """The plant read now (``record.READ_*`` then :data:`FLIGHT_CHANNELS`; phi is unwrapped):
        read from the FDM at each call, so that it holds after the FDM was run or set outside
        :meth:`advance` too (the loop takes :meth:`advance`'s reading instead, one read a step)."""
        return self._read()

    def state(self) -> np.ndarray:
        """``x`` (7,) from :meth:`reading` (the FDM now), a new array."""
        return np.array(self.reading()[READ_X:READ_X + 7])

    def V_fps(self) -> float:
        """The true airspeed now (ft/s)."""
        return self.reading()[READ_V]

    def known(self) -> Known:
        """The law's constants at trim (the runner takes g0/V from the measured speed)."""
        return self._known

    def apply(self, u: np.ndarray) -> None:
        """Command the deflections ``u`` (3,) array from trim."""
        u0 = self._u0
        da, dr, de = u.tolist()       # floats: numpy scalars would cost twice as much to add and to set
        self._set_da(u0[0] + da)
        self._set_dr(u0[1] + dr)
        self._set_de(u0[2] + de)

    def advance(self, dt: float) -> tuple:
        """Advance the law's step ``dt`` (s) with the command held; the plant's :meth:`reading` after it."""
        if dt != self._dt and abs(dt * self.rate_hz - 1.0) > 1e-9:
            raise ValueError(f"the JSBSim plant steps at {self.rate_hz:g} Hz, not dt = {dt}")
        return self._step(None)

    def stepper(self, dt: float):
        """:meth:`apply` and :meth:`advance` as one function of u (3,) from trim, or None to hold the
        command, that returns the reading after the law's step ``dt`` (s): the loop's one call
        into the plant a step."""
        if dt != self._dt and abs(dt * self.rate_hz - 1.0) > 1e-9:
            raise ValueError(f"the JSBSim plant steps at {self.rate_hz:g} Hz, not dt = {dt}")
        return self._step

    def _run_steps(self) -> None:
        """The law's step in JSBSim's steps, the gust fired on its step, paced to the wall clock."""
        n, run, first = self.fdm_steps, self._run, self._steps
        if first == 0:
            self._wall0 = time.perf_counter()       # realtime: the flight's clock starts with its first step
        self._steps = first + n
        gust = self._gust_step
        for i in range(n):
            if first + i == gust:
                Gust.fire(self.fdm)
            run()
        if self.realtime:
            ahead = self._steps / self.fdm_rate_hz - (time.perf_counter() - self._wall0)
            if ahead > 0:
                time.sleep(ahead)

    def surface_positions(self) -> np.ndarray:
        """The surfaces' positions (absolute, in their units) from :meth:`reading` (the FDM now), a
        new array."""
        return np.array(self.reading()[READ_SURFACES:READ_SURFACES + 3])

