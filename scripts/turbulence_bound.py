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

- Sideslip, causally: the least-variance causal law (LQ, sampled at ``RATE_HZ``) that knows the
  yaw plane's state (beta, r, the rudder) and the gust's exactly, without noise or delay, on
  Eq. 28's yaw plane at trim alpha, wings level (beta_dot = y_beta beta - r cos alpha0 +
  d(beta_g)/dt, r_dot = n_beta beta + n_r r + n_delta_r dr, the law setting the rudder's rate).
  It is designed on JSBSim's milspec lateral gust (first order, MIL-F-8785C's scale length at the
  turbulence's height, the records' sigma) and flown on the records, whose gust state is the gust
  sideslip itself. With the state known, no causal law, linear or not, has a smaller mean of
  beta^2 + weight rate^2 on this model. So no law whose rate stays within the rudder's limit R has
  an RMS sideslip below max over the weights of sqrt(J(weight) - weight R^2), J the LQ law's mean
  cost: printed as the bound, a bound on the mean square, not on e_max. Printed for each weight:
  the sideslip's e_max and RMS, the rudder rate asked (its max and RMS), and the e_max with the
  rate and travel clipped at the rudder's limits; and this package's law's e_max and RMS over the
  same window. The model leaves out what makes it optimistic: sensor noise and delay, the
  turbulence's yaw rate (which JSBSim's aerodynamics meet too), and the maneuver's bank, under
  which the body's lateral axis meets the gust's longitudinal and vertical components as well.

    python scripts/turbulence_bound.py                          # the F-16 at FC2, light turbulence, seeds 1-20
    python scripts/turbulence_bound.py --turbulence moderate
    python scripts/turbulence_bound.py --fc FC1 --maneuver f16-fig1
"""

import argparse
import math

import numpy as np
from scipy.linalg import expm, solve_discrete_are, solve_discrete_lyapunov
from scipy.signal import butter, filtfilt, lfilter

import jsbadapt.api
from jsbadapt import params
from jsbadapt.aircraft import load_aircraft
from jsbadapt.jsbsim_plant import TURBULENCE
from jsbadapt.names import W1_NAMES, W2_NAMES, WU_NAMES
from jsbadapt.runner import start

BANDWIDTHS_HZ = (0.5, 1.0, 1.5, 2.0, 3.0, 5.0)
# the causal floor's weights on the rudder's rate (per rad/s, against the sideslip's per rad)
RUDDER_RATE_WEIGHTS = (1e-4, 1e-5, 3e-6, 1e-6, 3e-7, 1e-7, 1e-8, 1e-9)
RATE_HZ = 100.0
# the zero-phase filter's and the differences' transients at the record's ends are not the gust's
EDGE_S = 0.5


def turbulence_readings(maneuver: str, aircraft: str, fc: str, turbulence: str, seed: int) -> dict:
    """``maneuver`` flown under ``jsbadapt fly``'s default law at ``RATE_HZ``: the turbulence's
    sideslip ``beta_g`` and roll rate ``p_g`` (rad, rad/s) at each step, the law's ``e_max_deg``
    (3,: phi, alpha|theta, beta) and its sideslip error ``e_beta`` (rad) at each step."""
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
    return {"beta_g": np.array(beta_g), "p_g": np.array(p_g), "e_max_deg": np.degrees(np.abs(result.e).max(axis=0)),
            "e_beta": np.asarray(result.e[:, 2])}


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


def lateral_scale_ft(height_ft: float) -> float:
    """MIL-F-8785C's lateral scale length L_v (ft) at ``height_ft`` above the ground: ``h / (0.177 +
    0.000823 h)^1.2`` up to 1,000 ft, 1,750 ft from 2,000 ft, linear between (as JSBSim's milspec)."""
    def low(h):
        return h / (0.177 + 0.000823 * h) ** 1.2
    h = max(float(height_ft), 10.0)
    if h <= 1000.0:
        return low(h)
    if h >= 2000.0:
        return 1750.0
    return low(1000.0) + (1750.0 - low(1000.0)) * (h - 1000.0) / 1000.0


def milspec_lateral(sigma_rad: float, scale_ft: float, V_fps: float) -> tuple:
    """JSBSim's milspec lateral gust (MIL-STD-1797A's form, FGWinds' eq. 31) as a gust sideslip:
    first order, ``beta_g_dot = -beta_g / tau + sigma sqrt(2 / tau) w`` for unit white noise ``w``,
    ``tau = L / (2 V)``, so that beta_g's standard deviation is ``sigma_rad``. (A (1, 1), B (1,), C (1,))."""
    tau = scale_ft / (2.0 * V_fps)
    return np.array([[-1.0 / tau]]), np.array([sigma_rad * math.sqrt(2.0 / tau)]), np.array([1.0])


def yaw_plane(y_beta: float, n_beta: float, n_r: float, n_delta_r: float, alpha0: float, gust: tuple,
              dt: float) -> tuple:
    """The yaw plane under the gust ``(A, B, C)`` (:func:`milspec_lateral`), sampled at ``dt`` (s)
    under a held rudder rate: state z = (beta_i (the inertial sideslip, rad), r (rad/s), dr (rad),
    the gust's m states), the aerodynamic sideslip ``beta = beta_i + C x_g``. (Ad (n, n), Bd (n,),
    the gust's step covariance Qd (n, n), the sideslip's row H (n,); n = 3 + m)."""
    Ag, Bg, Cg = gust
    n = 3 + len(Cg)
    A = np.zeros((n, n))
    A[0, 0], A[0, 1], A[0, 3:] = y_beta, -math.cos(alpha0), y_beta * Cg
    A[1, 0], A[1, 1], A[1, 2], A[1, 3:] = n_beta, n_r, n_delta_r, n_beta * Cg
    A[3:, 3:] = Ag
    B = np.zeros(n)
    B[2] = 1.0
    M = np.zeros((n + 1, n + 1))
    M[:n, :n], M[:n, n] = A * dt, B * dt
    E = expm(M)
    # the noise's step covariance (Van Loan): the integral of e^{A s} G G^T e^{A^T s} over the step
    G = np.zeros(n)
    G[3:] = Bg
    V = np.zeros((2 * n, 2 * n))
    V[:n, :n], V[:n, n:], V[n:, n:] = -A * dt, np.outer(G, G) * dt, A.T * dt
    EV = expm(V)
    return E[:n, :n], E[:n, n], EV[n:, n:].T @ EV[:n, n:], np.array([1.0, 0.0, 0.0, *Cg])


def lq_gain(Ad: np.ndarray, Bd: np.ndarray, H: np.ndarray, weight: float) -> np.ndarray:
    """The sampled law ``u = -K z`` (K (n,)) that minimises the mean of ``(H z)^2 + weight u^2``."""
    Q = np.outer(H, H) + 1e-14 * np.eye(len(H))     # rank one: the solver asks for a definite Q
    S = solve_discrete_are(Ad, Bd[:, None], Q, np.array([[weight]]))
    return (Bd @ S @ Ad) / (weight + Bd @ S @ Bd)


def lq_cost(Ad: np.ndarray, Bd: np.ndarray, Qd: np.ndarray, H: np.ndarray, weight: float, K: np.ndarray) -> float:
    """The stationary mean of ``(H z)^2 + weight u^2`` under ``u = -K z`` (inf where unstable)."""
    Acl = Ad - np.outer(Bd, K)
    if np.max(np.abs(np.linalg.eigvals(Acl))) >= 1.0:
        return math.inf
    X = solve_discrete_lyapunov(Acl, Qd)
    return float(H @ X @ H + weight * K @ X @ K)


def causal_sideslip_floor(beta_g: np.ndarray, w1: dict, w2: dict, wu: dict, alpha0: float, V_fps: float,
                          scale_ft: float, rate_limit: float, travel: float, weights=RUDDER_RATE_WEIGHTS) -> dict:
    """The causal floor (module docstring) over JSBSim's gust sideslips ``beta_g`` (rad, (seeds,
    samples) at ``RATE_HZ``): the law designed on :func:`milspec_lateral` at the records' sigma and
    ``scale_ft``, reading the gust's state, the gust sideslip itself, at each sample. For each of
    ``weights`` a dict: the sideslip's e_max and RMS (deg, (seeds,)), the rudder rate it asks for,
    largest and RMS (deg/s), and the e_max with the rate clipped at ``rate_limit`` and the travel at
    ``travel`` (rad/s, rad). Each over the record but its first and last ``EDGE_S``; and the bound
    (:func:`rms_floor`, deg) at ``rate_limit``."""
    n = beta_g.shape[1]
    inner = _inner(n)
    gust = milspec_lateral(math.sqrt(np.mean(beta_g[:, inner] ** 2)), scale_ft, V_fps)
    Ad, Bd, Qd, H = yaw_plane(w1["y_beta"], w2["n_beta"], w2["n_r"], wu["n_delta_r"], alpha0, gust, 1.0 / RATE_HZ)
    rows = []
    for weight in weights:
        K = lq_gain(Ad, Bd, H, weight)
        row = {"weight": weight}
        for clipped in (False, True):
            z = np.zeros((beta_g.shape[0], len(H)))
            beta, rate = np.empty((n, len(z))), np.empty((n, len(z)))
            for k in range(n):
                z[:, 3] = beta_g[:, k]
                u = -z @ K
                if clipped:
                    u = np.clip(u, -rate_limit, rate_limit)
                beta[k], rate[k] = z @ H, u
                z = z @ Ad.T + np.outer(u, Bd)
                if clipped:
                    z[:, 2] = np.clip(z[:, 2], -travel, travel)
            e = np.degrees(np.abs(beta[inner]).max(axis=0))
            if clipped:
                row["clipped_deg"] = e
            else:
                row["left_deg"], row["dr_rate_deg_s"] = e, np.degrees(np.abs(rate[inner]).max(axis=0))
                row["rms_deg"] = np.degrees(np.sqrt(np.mean(beta[inner] ** 2, axis=0)))
                row["dr_rate_rms_deg_s"] = np.degrees(np.sqrt(np.mean(rate[inner] ** 2, axis=0)))
        rows.append(row)
    return {"rows": rows, "rms_floor_deg": math.degrees(rms_floor(Ad, Bd, Qd, H, rate_limit))}


def rms_floor(Ad: np.ndarray, Bd: np.ndarray, Qd: np.ndarray, H: np.ndarray, rate_limit: float) -> float:
    """The least stationary RMS of ``H z`` (rad) any causal law that knows ``z`` can hold with its
    rate ``|u| <= rate_limit`` (rad/s): E[u^2] <= rate_limit^2, so E[(H z)^2] >= J(w) - w rate_limit^2
    for every weight w, J(w) the LQ law's least mean cost (:func:`lq_cost`); the largest of those
    over a grid of weights (1e-12 to 1, 10 a decade)."""
    best = 0.0
    for w in np.logspace(-12.0, 0.0, 121):
        J = lq_cost(Ad, Bd, Qd, H, w, lq_gain(Ad, Bd, H, w))
        best = max(best, J - w * rate_limit ** 2)
    return math.sqrt(best)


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
    height = ac.flight_condition(args.fc).turbulence_at_ft
    floor = causal_sideslip_floor(beta_g, dict(zip(W1_NAMES, ps.w1)), w2, wu, math.radians(ps.fc.alpha0_deg),
                                  ps.fc.V_fps, lateral_scale_ft(height), math.radians(rate[1]), math.radians(travel[1]))
    inner = _inner(n)
    e_law = np.degrees(np.array([f["e_beta"][:n] for f in flown])[:, inner])
    print(f"\nSideslip, causally: the least-variance law at {RATE_HZ:g} Hz that knows the yaw plane's state and the "
          f"gust's, on the same records (JSBSim's milspec lateral gust at {height:g} ft above the ground, L "
          f"{lateral_scale_ft(height):.0f} ft), beside the default law over the same window (its first and last "
          f"{EDGE_S:g} s left out): e_max p95 {np.percentile(np.abs(e_law).max(axis=1), 95):.2f} deg, RMS "
          f"{np.sqrt(np.mean(e_law ** 2)):.2f}\n")
    print("| rudder rate weight | sideslip e_max p95 (deg) | sideslip RMS (deg) | rudder rate asked, max p95 (deg/s) | "
          f"its RMS (deg/s) | e_max p95 within the rudder's {rate[1]:.0f} deg/s and {travel[1]:.0f} deg (deg) |")
    print("| --- | --- | --- | --- | --- | --- |")
    for row in floor["rows"]:
        clipped = np.percentile(row["clipped_deg"], 95)
        print(f"| {row['weight']:g} | {np.percentile(row['left_deg'], 95):.2f} | {np.sqrt(np.mean(row['rms_deg'] ** 2)):.2f} | "
              f"{np.percentile(row['dr_rate_deg_s'], 95):.0f} | {np.sqrt(np.mean(row['dr_rate_rms_deg_s'] ** 2)):.0f} | "
              f"{clipped:.2f}{' (departs)' if clipped > 5 else ''} |")
    print(f"\nNo causal law on this model with its rudder rate within {rate[1]:.0f} deg/s holds the sideslip's RMS "
          f"below {floor['rms_floor_deg']:.2f} deg.")
    print(f"\nRoll: the turbulence's rolling moment max p95 {np.percentile(np.abs(moment).max(axis=1), 95):.1f} "
          f"rad/s^2; aileron {travel[0]:.1f} deg, {rate[0]:.0f} deg/s\n")
    r_rows = [roll_bound(moment, w2["l_p"], wu["l_delta_a"], f) for f in BANDWIDTHS_HZ]
    _table("roll", [(r["left_deg"], r["da_deg"], r["da_rate_deg_s"]) for r in r_rows], "aileron")


if __name__ == "__main__":
    main()
