"""How small any law could hold the sideslip and the roll in JSBSim's turbulence with the aircraft's
rudder and aileron: bounds from the turbulence alone, printed as markdown tables.

The maneuver is flown under the default law and JSBSim read at each step: the turbulence's
sideslip (the aerodynamic sideslip less the inertial one: the air's lateral velocity over the
airspeed) and its roll rate (``atmosphere/p-turb-rad_sec``, which the aerodynamics meets as
p - p_turb). The turbulence is drawn in time from its seed, so it is the same, to first order,
under any law flying the same path. For each bandwidth f_c each disturbance is split by a
zero-phase low-pass at f_c: the part below is what a law of that bandwidth could cancel
(non-causally and without delay, so the bounds are optimistic), the part above is left.

- Sideslip: a law holds the aerodynamic sideslip at zero by turning the nose with the gust,
  r = d(beta_g)/dt, so r_dot = n_r r + n_delta_r dr (Eq. 28's yaw equation at zero aerodynamic
  sideslip, wings level). Printed: the sideslip left above f_c, and the rudder and rudder rate that
  cancelling the part below needs.
- Roll: the turbulence's rolling moment is -l_p p_turb + l_beta beta_g (Eq. 28's roll equation at
  trim alpha, the whole gust sideslip, as if no law held any of it). Cancelling the part below f_c
  takes da = -moment / l_delta_a; the part above moves the roll angle through
  phi = moment / (s (s - l_p)), less what of that is below f_c (the law's to take back). Printed:
  that roll left, and the aileron and aileron rate needed.

Where a surface needed passes its rate or travel, that part is out of reach of any law.

    python scripts/turbulence_bound.py                          # the F-16 at FC2, light turbulence, seeds 1-20
    python scripts/turbulence_bound.py --turbulence moderate
    python scripts/turbulence_bound.py --fc FC1 --maneuver f16-fig1
"""

import argparse
import math

import numpy as np
from scipy.signal import butter, filtfilt, lfilter

import jsbadapt.api
from jsbadapt import params
from jsbadapt.aircraft import load_aircraft
from jsbadapt.jsbsim_plant import TURBULENCE
from jsbadapt.names import W2_NAMES, WU_NAMES
from jsbadapt.runner import start

BANDWIDTHS_HZ = (0.5, 1.0, 1.5, 2.0, 3.0, 5.0)
RATE_HZ = 100.0
# the zero-phase filter's and the differences' transients at the record's ends are not the gust's
EDGE_S = 0.5


def turbulence_readings(maneuver: str, aircraft: str, fc: str, turbulence: str, seed: int) -> dict:
    """``maneuver`` flown under ``jsbadapt fly``'s default law at ``RATE_HZ``: the turbulence's
    sideslip ``beta_g`` and roll rate ``p_g`` (rad, rad/s) at each step, and the law's ``e_max_deg``
    (3,: phi, alpha|theta, beta)."""
    c = jsbadapt.api.case(maneuver=maneuver, aircraft=aircraft, fc=fc, rate=RATE_HZ, turbulence=turbulence,
                          turbulence_seed=seed)
    flight, _ = start(c)
    fdm, beta_g, p_g = flight.plant.fdm, [], []
    while flight.step():
        inertial = math.asin(fdm["velocities/v-fps"] / math.hypot(fdm["velocities/vg-fps"], fdm["velocities/v-down-fps"]))
        beta_g.append(fdm["aero/beta-rad"] - inertial)
        p_g.append(fdm["atmosphere/p-turb-rad_sec"])
    result = flight.result()
    if result.diverged:
        raise SystemExit(f"seed {seed}: the law diverged at {result.diverged_at_s:.2f} s ({result.reason})")
    return {"beta_g": np.array(beta_g), "p_g": np.array(p_g), "e_max_deg": np.degrees(np.abs(result.e).max(axis=0))}


def _split(signal: np.ndarray, f_c_hz: float) -> np.ndarray:
    """The part of ``signal`` (seeds, samples at ``RATE_HZ``) below ``f_c_hz``: a zero-phase
    second-order Butterworth low-pass."""
    b, a = butter(2, f_c_hz / (RATE_HZ / 2.0))
    return filtfilt(b, a, signal, axis=1, method="gust")


def _inner(n: int) -> slice:
    return slice(int(EDGE_S * RATE_HZ), n - int(EDGE_S * RATE_HZ))


def sideslip_bound(beta_g_deg: np.ndarray, n_r: float, n_delta_r: float, f_c_hz: float) -> dict:
    """For gust sideslips ``beta_g_deg`` (seeds, samples at ``RATE_HZ``): the e_max (deg) each seed
    keeps above ``f_c_hz``, and the largest rudder (deg) and rudder rate (deg/s) that cancelling the
    part below needs (``n_r`` 1/s, ``n_delta_r`` 1/s^2 per rad), each (seeds,), over the record but
    its first and last ``EDGE_S``."""
    low, dt = _split(beta_g_deg, f_c_hz), 1.0 / RATE_HZ
    r = np.gradient(low, dt, axis=1)
    dr = (np.gradient(r, dt, axis=1) - n_r * r) / n_delta_r
    inner = _inner(beta_g_deg.shape[1])
    return {"left_deg": np.abs(beta_g_deg - low)[:, inner].max(axis=1), "dr_deg": np.abs(dr[:, inner]).max(axis=1),
            "dr_rate_deg_s": np.abs(np.gradient(dr, dt, axis=1)[:, inner]).max(axis=1)}


def roll_bound(moment: np.ndarray, l_p: float, l_delta_a: float, f_c_hz: float) -> dict:
    """For the turbulence's rolling moments ``moment`` (seeds, samples at ``RATE_HZ``; rad/s^2): the
    roll angle (deg) the part above ``f_c_hz`` leaves, through phi = moment / (s (s - l_p)) (``l_p``
    1/s, negative) from rest, and the largest aileron (deg) and aileron rate (deg/s) that cancelling
    the part below needs (``l_delta_a`` 1/s^2 per rad), each (seeds,), over the record but its
    first and last ``EDGE_S``."""
    low, dt = _split(moment, f_c_hz), 1.0 / RATE_HZ
    # phi'' = l_p phi' + m, exactly sampled under a held m: the rate's pole at l_p, the angle its sum
    a = math.exp(l_p * dt)
    rate = lfilter([(a - 1.0) / l_p], [1.0, -a], moment - low, axis=1)
    phi = np.cumsum(rate, axis=1) * dt
    phi -= _split(phi, f_c_hz)          # the drift it leaves is below f_c: the law's to take back
    da = np.degrees(-low / l_delta_a)
    inner = _inner(moment.shape[1])
    return {"left_deg": np.degrees(np.abs(phi[:, inner]).max(axis=1)), "da_deg": np.abs(da[:, inner]).max(axis=1),
            "da_rate_deg_s": np.abs(np.gradient(da, dt, axis=1)[:, inner]).max(axis=1)}


def _table(title: str, rows, surface: str) -> None:
    print(f"| cancelled up to (Hz) | {title} left above it, e_max p95 (deg) | {surface} needed, max p95 (deg) | "
          f"{surface} rate needed, max p95 (deg/s) |")
    print("| --- | --- | --- | --- |")
    for f_c, (left, travel, rate) in zip(BANDWIDTHS_HZ, rows):
        print(f"| {f_c:g} | {np.percentile(left, 95):.2f} | {np.percentile(travel, 95):.1f} | "
              f"{np.percentile(rate, 95):.0f} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--aircraft", default="f16")
    ap.add_argument("--fc", default="FC2")
    ap.add_argument("--maneuver", default="paper-fig3")
    ap.add_argument("--turbulence", default="light", choices=sorted(TURBULENCE))
    ap.add_argument("--seeds", type=int, default=20, help="turbulence seeds 1..N (default 20, the campaign's)")
    args = ap.parse_args()
    ac = load_aircraft(args.aircraft)
    if ac.units[:2] != ("rad", "rad"):
        raise SystemExit(f"{ac.name}'s aileron or rudder is normalised: these bounds are written for surfaces in rad")
    ps = params.load(ac.params_path(args.fc))
    w2, wu = dict(zip(W2_NAMES, ps.w2)), dict(zip(WU_NAMES, ps.wu))
    travel, rate = np.degrees(ac.limits()[1]), np.degrees(ac.rate_limits()[1])
    flown = [turbulence_readings(args.maneuver, args.aircraft, args.fc, args.turbulence, s)
             for s in range(1, args.seeds + 1)]
    n = min(len(f["beta_g"]) for f in flown)
    beta_g = np.array([f["beta_g"][:n] for f in flown])
    moment = -w2["l_p"] * np.array([f["p_g"][:n] for f in flown]) + w2["l_beta"] * beta_g
    law = np.percentile([f["e_max_deg"] for f in flown], 95, axis=0)
    print(f"{ac.name} {args.fc}, {args.maneuver} at {RATE_HZ:g} Hz, {args.turbulence} turbulence, seeds 1-{args.seeds}; "
          f"the default law's e_max p95: roll {law[0]:.2f} deg, sideslip {law[2]:.2f}\n")
    print(f"Sideslip: the turbulence's own e_max p95 {np.percentile(np.abs(np.degrees(beta_g)).max(axis=1), 95):.2f} "
          f"deg; rudder {travel[1]:.0f} deg, {rate[1]:.0f} deg/s\n")
    s_rows = [sideslip_bound(np.degrees(beta_g), w2["n_r"], wu["n_delta_r"], f) for f in BANDWIDTHS_HZ]
    _table("sideslip", [(r["left_deg"], r["dr_deg"], r["dr_rate_deg_s"]) for r in s_rows], "rudder")
    print(f"\nRoll: the turbulence's rolling moment max p95 {np.percentile(np.abs(moment).max(axis=1), 95):.1f} "
          f"rad/s^2; aileron {travel[0]:.1f} deg, {rate[0]:.0f} deg/s\n")
    r_rows = [roll_bound(moment, w2["l_p"], wu["l_delta_a"], f) for f in BANDWIDTHS_HZ]
    _table("roll", [(r["left_deg"], r["da_deg"], r["da_rate_deg_s"]) for r in r_rows], "aileron")


if __name__ == "__main__":
    main()
