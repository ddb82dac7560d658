"""How small any law could hold the sideslip in JSBSim's turbulence with the aircraft's rudder: a bound
from the turbulence alone, printed as a markdown table.

The turbulence's sideslip is the aerodynamic sideslip less the inertial one (the air's lateral
velocity over the airspeed), read from JSBSim at each step of the maneuver flown under the default
law (the turbulence is drawn in time from its seed, so it is the same, to first order, under any law
flying the same path). A law holds the aerodynamic sideslip at
zero by turning the nose with the gust: r = d(beta_g)/dt, so r_dot = n_r r + n_delta_r dr (Eq. 28's yaw
equation at zero aerodynamic sideslip, wings level). For each bandwidth f_c the gust's sideslip is
split by a zero-phase low-pass at f_c: the part below is what a law of that bandwidth could cancel
(non-causally, without delay: the bound is optimistic), and the rudder that cancelling it needs is
printed beside the part above, the error left. Where the rudder needed passes the aircraft's rate
and travel, that part is out of reach of any law.

    python scripts/gust_sideslip_bound.py                       # the F-16 at FC2, light turbulence, seeds 1-20
    python scripts/gust_sideslip_bound.py --fc FC1 --maneuver f16-fig1
"""

import argparse
import math

import numpy as np
from scipy.signal import butter, filtfilt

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


def gust_sideslip_deg(maneuver: str, aircraft: str, fc: str, turbulence: str, seed: int) -> tuple[np.ndarray, float]:
    """The turbulence's sideslip (deg) at each of ``RATE_HZ``'s steps of ``maneuver`` flown under
    ``jsbadapt fly``'s default law, and the law's sideslip e_max (deg) in it."""
    c = jsbadapt.api.case(maneuver=maneuver, aircraft=aircraft, fc=fc, rate=RATE_HZ, turbulence=turbulence,
                      turbulence_seed=seed)
    flight, _ = start(c)
    fdm, out = flight.plant.fdm, []
    while flight.step():
        inertial = math.asin(fdm["velocities/v-fps"] / math.hypot(fdm["velocities/vg-fps"], fdm["velocities/v-down-fps"]))
        out.append(math.degrees(fdm["aero/beta-rad"] - inertial))
    result = flight.result()
    if result.diverged:
        raise SystemExit(f"seed {seed}: the law diverged at {result.diverged_at_s:.2f} s ({result.reason})")
    return np.array(out), float(np.degrees(np.abs(result.e[:, 2]).max()))


def bound(beta_g_deg: np.ndarray, n_r: float, n_delta_r: float, f_c_hz: float) -> dict:
    """For gust sideslips ``beta_g_deg`` (seeds, samples at ``RATE_HZ``): the e_max (deg) each seed
    keeps above ``f_c_hz``, and the largest rudder (deg) and rudder rate (deg/s) that cancelling the
    part below needs (``n_r`` 1/s, ``n_delta_r`` 1/s^2 per rad), each (seeds,), over the record but
    its first and last ``EDGE_S``."""
    b, a = butter(2, f_c_hz / (RATE_HZ / 2.0))
    low = filtfilt(b, a, beta_g_deg, axis=1, method="gust")
    dt = 1.0 / RATE_HZ
    r = np.gradient(low, dt, axis=1)
    dr = (np.gradient(r, dt, axis=1) - n_r * r) / n_delta_r
    inner = slice(int(EDGE_S * RATE_HZ), beta_g_deg.shape[1] - int(EDGE_S * RATE_HZ))
    return {"left_deg": np.abs(beta_g_deg - low)[:, inner].max(axis=1), "dr_deg": np.abs(dr[:, inner]).max(axis=1),
            "dr_rate_deg_s": np.abs(np.gradient(dr, dt, axis=1)[:, inner]).max(axis=1)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--aircraft", default="f16")
    ap.add_argument("--fc", default="FC2")
    ap.add_argument("--maneuver", default="paper-fig3")
    ap.add_argument("--turbulence", default="light", choices=sorted(TURBULENCE))
    ap.add_argument("--seeds", type=int, default=20, help="turbulence seeds 1..N (default 20, the campaign's)")
    args = ap.parse_args()
    ac = load_aircraft(args.aircraft)
    if ac.units[1] != "rad":
        raise SystemExit(f"{ac.name}'s rudder is normalised: this bound is written for a rudder in rad")
    ps = params.load(ac.params_path(args.fc))
    n_r, n_delta_r = ps.w2[W2_NAMES.index("n_r")], ps.wu[WU_NAMES.index("n_delta_r")]
    travel, rate = math.degrees(ac.limits()[1, 1]), math.degrees(ac.rate_limits()[1, 1])
    flown = [gust_sideslip_deg(args.maneuver, args.aircraft, args.fc, args.turbulence, s)
             for s in range(1, args.seeds + 1)]
    G = np.array([g for g, _ in flown])
    print(f"{ac.name} {args.fc}, {args.maneuver} at {RATE_HZ:g} Hz, {args.turbulence} turbulence, seeds "
          f"1-{args.seeds}: the turbulence's sideslip e_max p95 {np.percentile(np.abs(G).max(axis=1), 95):.2f} deg, "
          f"the default law's {np.percentile([e for _, e in flown], 95):.2f}; rudder {travel:.0f} deg, {rate:.0f} deg/s\n")
    print("| cancelled up to (Hz) | sideslip left above it, e_max p95 (deg) | rudder needed, max p95 (deg) | "
          "rudder rate needed, max p95 (deg/s) |")
    print("| --- | --- | --- | --- |")
    for f_c in BANDWIDTHS_HZ:
        row = bound(G, n_r, n_delta_r, f_c)
        print(f"| {f_c:g} | {np.percentile(row['left_deg'], 95):.2f} | {np.percentile(row['dr_deg'], 95):.1f} | "
              f"{np.percentile(row['dr_rate_deg_s'], 95):.0f} |")


if __name__ == "__main__":
    main()
