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

# MIL-F-8785C turbulence as JSBSim models it (atmosphere/turb-type 3, Dryden): wind at 20 ft
# (below 1,000 ft) and the probability-of-exceedance index of the intensity (above 2,000 ft)
TURBULENCE = {"light": (25.3, 3), "moderate": (50.6, 4), "severe": (75.9, 6)}
FDM_RATE_HZ = 1000.0
# JSBSim's 1-cosine gust (FGWinds), its frame 3: the direction is in local north, east, down axes
COSINE_GUST = "atmosphere/cosine-gust/"
GUST_FRAME_LOCAL = 3
# check()'s reason when the centre of gravity or any contact point (gear, nose, wing tip) meets the terrain
GROUND_CONTACT = "ground contact"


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
            fdm[COSINE_GUST + name] = float(value)

    @staticmethod
    def fire(fdm) -> None:
        fdm[COSINE_GUST + "start"] = 1.0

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
    :func:`flightgear_directive`); ``realtime`` paces the flight to the wall clock. Each step of
    the law it logs :data:`FLIGHT_CHANNELS` (:meth:`flight_log`)."""

    name = "jsbsim"
    continuous = False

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
            fdm[prop] = value
        if self.turbulence:
            w20, severity = TURBULENCE[self.turbulence]
            fdm["simulation/randomseed"] = self.turbulence_seed
            fdm["atmosphere/turb-type"] = 3
            fdm["atmosphere/turbulence/milspec/windspeed_at_20ft_fps"] = w20
            fdm["atmosphere/turbulence/milspec/severity"] = severity
        if self.gust is not None:
            self.gust.arm(fdm)
        self._steps = 0
        self._gust_step = None if self.gust is None else int(round(self.gust.start_s * self.fdm_rate_hz))
        self.trim_u = np.array(self.trim["u0_rad"])
        self._u0 = tuple(float(v) for v in self.trim_u)
        ixx, iyy, izz = (fdm[f"inertia/i{a}{a}-slugs_ft2"] for a in "xyz")
        self.inertia = ((izz - iyy) / ixx, (izz - ixx) / iyy, (iyy - ixx) / izz)
        self.g0 = fdm["accelerations/gravity-ft_sec2"]
        self.autothrottle = Autothrottle(self.trim["V_fps"], self.trim["throttle"]) if self.use_autothrottle else None
        self._throttle_every = max(1, int(round(self.rate_hz / Autothrottle.RATE_HZ)))
        self._throttle_in = 0
        self._known = known(*self.inertia, self.trim["alpha_rad"], self.trim["theta_rad"], self.g0 / self.trim["V_fps"])
        self._phi = fdm["attitude/phi-rad"]
        # property nodes: a node's get and set cost a tenth of fdm[name] (the loop runs at 1 kHz)
        node = fdm.get_property_manager().get_node
        self._getters = [node(p).get_double_value for p in STATE_PROPERTIES]
        self._positions = [node(p).get_double_value for p in self.pos_props]
        self._set_da, self._set_dr, self._set_de = (node(p).set_double_value for p in self.cmd_props)
        # every engine: one left at its trim throttle would push the aircraft off its speed asymmetrically
        engines = fdm.get_propulsion().get_num_engines()
        self._set_throttles = [node(f"fcs/throttle-cmd-norm[{i}]").set_double_value for i in range(engines)]
        self._get_V = node("velocities/vt-fps").get_double_value
        self._get_agl = node("position/h-agl-ft").get_double_value
        # the ground's reaction on any contact point: a long aircraft's nose or wing tip touches with
        # its centre of gravity still far above the terrain (the Concorde's, inverted and nose down)
        self._get_contact = [node(f"forces/fb{a}-gear-lbs").get_double_value for a in "xyz"]
        self._run = fdm.run
        self._x, self._surfaces = np.empty(7), np.empty(3)
        self._channels = [node(p).get_double_value for _, p in FLIGHT_CHANNELS]
        self._log: list = []
        self._log_now()
        return self.state().copy()

    def _log_now(self) -> None:
        g = self._channels       # six calls written out: a generator costs twice as much, every step
        self._log.append((g[0](), g[1](), g[2](), g[3](), g[4](), g[5]()))

    def flight_log(self, n: int | None = None) -> dict:
        """The logged channels (:data:`FLIGHT_CHANNELS`, by name with their units) of the trim and
        every step since, the first ``n`` of them: one a row of the run's record."""
        log = np.array(self._log[:n], float).reshape(-1, len(FLIGHT_CHANNELS))
        return {name: log[:, i] for i, (name, _) in enumerate(FLIGHT_CHANNELS)}

    def state(self) -> np.ndarray:
        """``x`` (7,); phi is unwrapped (JSBSim reports it in [-pi, pi], a 360 deg roll needs it
        whole). The array is the plant's own, refilled by the next call: copy it to keep it."""
        x = self._x
        g = self._getters
        x[0], x[1], x[2], x[3], x[4], x[5], x[6] = g[0](), g[1](), g[2](), g[3](), g[4](), g[5](), g[6]()
        self._phi += math.remainder(x[5] - self._phi, 2.0 * math.pi)
        x[5] = self._phi
        return x

    def V_fps(self) -> float:
        return self._get_V()

    def known(self) -> Known:
        """The law's constants at trim (the runner takes g0/V from the measured speed)."""
        return self._known

    def apply(self, u: np.ndarray) -> None:
        u0 = self._u0
        self._set_da(u0[0] + u[0])
        self._set_dr(u0[1] + u[1])
        self._set_de(u0[2] + u[2])

    def advance(self, dt: float) -> None:
        if dt != self._dt and abs(dt * self.rate_hz - 1.0) > 1e-9:
            raise ValueError(f"the JSBSim plant steps at {self.rate_hz:g} Hz, not dt = {dt}")
        if self.autothrottle is not None:
            self._throttle_in -= 1
            if self._throttle_in <= 0:
                self._throttle_in = self._throttle_every
                throttle = self.autothrottle(self._get_V(), dt * self._throttle_every)
                for set_throttle in self._set_throttles:
                    set_throttle(throttle)
        n, run = self.fdm_steps, self._run      # the command written by apply() holds over the law's step
        first = self._steps
        if first == 0:
            self._wall0 = time.perf_counter()       # realtime: the flight's clock starts with its first step
        self._steps = first + n
        gust = self._gust_step
        if gust is not None and first <= gust < first + n:
            for i in range(n):
                if first + i == gust:
                    Gust.fire(self.fdm)
                run()
        elif n == 1:
            run()
        else:
            for _ in range(n):
                run()
        self._log_now()
        if self.realtime:
            ahead = self._steps / self.fdm_rate_hz - (time.perf_counter() - self._wall0)
            if ahead > 0:
                time.sleep(ahead)

    def surface_positions(self) -> np.ndarray:
        """The surfaces' positions (absolute, in their units); refilled by the next call."""
        s, g = self._surfaces, self._positions
        s[0], s[1], s[2] = g[0](), g[1](), g[2]()
        return s

    def check(self) -> str | None:
        c = self._get_contact
        if self._get_agl() <= 0.0 or c[0]() != 0.0 or c[1]() != 0.0 or c[2]() != 0.0:
            return GROUND_CONTACT
        return None
