"""The law's small 3 x 3 array helpers against numpy's linear algebra on random matrices.

``hadamard_ratio`` is |det M| / prod(row norms) (its docstring; numpy's det and norms here), and
``_inv3`` the inverse (numpy's inv). Random dense matrices, so that every entry takes part.
"""

import numpy as np
import pytest

from jsbadapt.law import W1H, W2H, WUH, XI_SIZE, XS, _inv3, hadamard_ratio, initial_state


def test_hadamard_ratio_and_inverse_are_numpys(rng):
    for _ in range(50):
        M = rng.normal(size=(3, 3))
        want = abs(np.linalg.det(M)) / np.prod(np.linalg.norm(M, axis=1))
        np.testing.assert_allclose(hadamard_ratio(M), want, rtol=1e-12)
        np.testing.assert_allclose(_inv3(M), np.linalg.inv(M), rtol=1e-9, atol=1e-12 * np.abs(np.linalg.inv(M)).max())
    # the extremes of the ratio: 1 for orthogonal rows, 0 for a repeated row
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    assert abs(hadamard_ratio(3.0 * Q) - 1.0) < 1e-12
    assert hadamard_ratio(np.array([[1.0, 2.0, 3.0], [1.0, 2.0, 3.0], [0.0, 1.0, 0.0]])) == 0.0


def test_a_matrix_with_a_zero_row_has_the_ratio_of_a_singular_one():
    # det = 0 and a row norm 0: the ratio's 0 / 0 is taken as singular (a Dh whose m_delta_e_hat
    # reached 0 has a zero pitch row), never as well conditioned
    assert hadamard_ratio(np.array([[1.0, 2.0, 0.0], [0.0, 0.0, 0.0], [3.0, -1.0, 0.0]])) == 0.0

def test_the_law_states_layout():
    # xi = (xs (3), w1h (2), w2h (14), wuh (7)) end to end: the sizes of controller.md's w1, w2 and wu
    assert [(sl.start, sl.stop) for sl in (XS, W1H, W2H, WUH)] == [(0, 3), (3, 5), (5, 19), (19, 26)]
    assert XI_SIZE == 26


def test_the_initial_state_is_the_papers_by_default(rng):
    # Sec. VI: xs(0) = 0, w1h(0) = w2h(0) = 0, "the initial value of wuh was assumed to be only 10%"
    wu = rng.normal(size=7)
    xi = initial_state(wu)
    assert xi.shape == (26,)
    np.testing.assert_array_equal(xi[:19], 0.0)
    np.testing.assert_allclose(xi[19:], 0.1 * wu, rtol=1e-15)


def test_each_axis_of_the_identifier_fits_its_own_parameters():
    # Eq. 28 per axis: roll wp and the roll effectiveness, pitch wq and m_delta_e, yaw wr and the
    # yaw effectiveness, in that order (the regressors of _ls_into follow it)
    from jsbadapt.law import LS_SIZES, LS_THETA
    from jsbadapt.names import W1_NAMES, W2_NAMES, WP_NAMES, WQ_NAMES, WR_NAMES, WU_NAMES
    names = W1_NAMES + W2_NAMES + WU_NAMES            # xi[3:26]
    want = (list(WP_NAMES) + ["l_delta_a", "l_alpha_delta_a", "l_delta_r"], list(WQ_NAMES) + ["m_delta_e"],
            list(WR_NAMES) + ["n_delta_a", "n_alpha_delta_a", "n_delta_r"])
    got = [names[i - W1H.start] for i in LS_THETA]
    assert [len(w) for w in want] == list(LS_SIZES)
    assert got == want[0] + want[1] + want[2]


def _constrained(rng, n_rows=1):
    from jsbadapt.law import LawConfig
    rows = np.zeros((n_rows, 8))
    rows[:, :7] = rng.normal(size=(n_rows, 7))
    rows[:, 7] = rng.normal(size=n_rows)
    return LawConfig(constraints=rows, L3=rng.uniform(1.0, 20.0, 7)), rows


def test_remark_1_removes_only_the_outward_part_of_an_update_on_an_active_constraint(rng):
    # a . wuh >= b active: the projected update has a . wuh_dot = 0 and differs from the raw one
    # along L3^-1 a (the adaptation gain's metric); an inward update, or one off the constraint, passes
    from jsbadapt.law import _project_rate
    for _ in range(20):
        cfg, rows = _constrained(rng)
        a, b, L3 = rows[0, :7], rows[0, 7], cfg.L3
        xi = initial_state(rng.normal(size=7))
        xi[WUH] += a * (b - 1e-12 - a @ xi[WUH]) / (a @ a)  # onto the boundary (a rounding outside)
        d = rng.normal(size=(1, 26))
        outward = d[0, WUH] - a * (abs(a @ d[0, WUH]) + 1.0) / (a @ a)
        d[0, WUH] = outward
        raw = d.copy()
        _project_rate(d, 0, WUH.start, xi, cfg.gains[0])
        step = d[0, WUH] - raw[0, WUH]
        assert abs(a @ d[0, WUH]) < 1e-9 * np.abs(raw[0, WUH]).sum()
        np.testing.assert_allclose(step / np.linalg.norm(step), (a / L3) / np.linalg.norm(a / L3), atol=1e-9)
        np.testing.assert_array_equal(d[0, :WUH.start], raw[0, :WUH.start])
        inward = raw.copy()
        inward[0, WUH] = outward - 2.0 * a * (a @ outward) / (a @ a)     # its a-component reflected: a . d > 0
        kept = inward.copy()
        _project_rate(kept, 0, WUH.start, xi, cfg.gains[0])
        np.testing.assert_array_equal(kept, inward)
        inside = xi.copy()
        inside[WUH] += a / (a @ a)                          # slack 1: not active
        kept = raw.copy()
        _project_rate(kept, 0, WUH.start, inside, cfg.gains[0])
        np.testing.assert_array_equal(kept, raw)


@pytest.mark.parametrize("axis, coefs", [(0, {2: 1.0}), (0, {0: 1.0, 1: -0.2}), (1, {3: -1.0}), (2, {4: 1.0, 5: 0.3})])
def test_remark_1_for_least_squares_projects_the_whole_axis_in_its_covariances_metric(rng, axis, coefs):
    # a . wuh >= b active under the identifier: the projected update has a . wuh_dot = 0 and differs
    # from the raw one along P c over the axis's theta (c: a in that axis's coordinates), so the
    # w2h entries P couples to the bounded one stop with it; the other axes' updates are left
    from jsbadapt.law import LS_P_OFF, LS_SIZES, LS_THETA, XI_LS_SIZE, LawConfig, _project_ls_rate
    off = (0, LS_SIZES[0], LS_SIZES[0] + LS_SIZES[1])[axis]
    n = LS_SIZES[axis]
    theta = LS_THETA[off:off + n]
    a = np.zeros(7)
    for i, v in coefs.items():
        a[i] = v
    for _ in range(10):
        b = rng.normal()
        cfg = LawConfig(adaptation="ls", constraints=np.append(a, b)[None, :])
        xi = initial_state(rng.normal(size=7), ls_p0=1.0)
        M = rng.normal(size=(n, n))
        P = M @ M.T + 0.1 * np.eye(n)               # a covariance with every entry coupled
        xi[LS_P_OFF[axis]:LS_P_OFF[axis] + n * n] = P.ravel()
        xi[WUH] += a * (b - 1e-12 - a @ xi[WUH]) / (a @ a)   # onto the boundary (a rounding outside)
        d = rng.normal(size=(1, XI_LS_SIZE))
        d[0, WUH] -= a * (abs(a @ d[0, WUH]) + 1.0) / (a @ a)  # outward
        raw = d.copy()
        _project_ls_rate(d, 0, 0, xi, cfg.gains[0])
        c = np.array([a[i - WUH.start] if WUH.start <= i < WUH.stop else 0.0 for i in theta])
        step = d[0, theta] - raw[0, theta]
        assert abs(a @ d[0, WUH]) < 1e-9 * np.abs(raw[0, WUH]).sum()
        np.testing.assert_allclose(step / np.linalg.norm(step), P @ c / np.linalg.norm(P @ c), atol=1e-9)
        others = np.setdiff1d(np.arange(XI_LS_SIZE), theta)
        np.testing.assert_array_equal(d[0, others], raw[0, others])


@pytest.mark.parametrize("axis", [0])
def test_the_damping_bound_stops_a_damping_estimate_at_zero_in_its_axiss_covariance_metric(rng, axis):
    # ls_damping_bound: l_p (place 1 of the roll axis) at zero and pushed up: the projected
    # update holds it (its rate 0) and moves the axis's theta along P e_1; below zero, or pushed down,
    # the update is left; every other entry is left; and an estimate a step carried above zero is
    # set back to it
    from jsbadapt.errors import InputError
    from jsbadapt.law import (LS_DAMPING_PLACE, LS_OFFSETS, LS_P_OFF, LS_SIZES, LS_THETA, XI_LS_SIZE, LawConfig,
                              _project_ls_rate, project_estimates)
    off = LS_OFFSETS[axis]
    n = LS_SIZES[axis]
    assert LS_DAMPING_PLACE[axis] == (axis, 1)
    theta, damping = LS_THETA[off:off + n], LS_THETA[off + 1]
    cfg = LawConfig(adaptation="ls", ls_damping_bound=True)
    for _ in range(10):
        xi = initial_state(rng.normal(size=7), ls_p0=1.0)
        M = rng.normal(size=(n, n))
        P = M @ M.T + 0.1 * np.eye(n)
        xi[LS_P_OFF[axis]:LS_P_OFF[axis] + n * n] = P.ravel()
        for a, place in LS_DAMPING_PLACE:                       # the other axes' inside their bound
            xi[LS_THETA[LS_OFFSETS[a] + place]] = -1.0
        xi[damping] = 0.0
        d = rng.normal(size=(1, XI_LS_SIZE))
        d[0, damping] = abs(d[0, damping]) + 0.5               # outward
        raw = d.copy()
        _project_ls_rate(d, 0, 0, xi, cfg.gains[0])
        assert abs(d[0, damping]) < 1e-12
        step = d[0, theta] - raw[0, theta]
        np.testing.assert_allclose(step / np.linalg.norm(step), -P[:, 1] / np.linalg.norm(P[:, 1]), atol=1e-9)
        others = np.setdiff1d(np.arange(XI_LS_SIZE), theta)
        np.testing.assert_array_equal(d[0, others], raw[0, others])
        for value, push in ((-0.1, 1.0), (0.0, -1.0)):         # inside, or pushed inward: left
            xi[damping] = value
            d = raw.copy()
            d[0, damping] = push
            kept = d.copy()
            _project_ls_rate(d, 0, 0, xi, cfg.gains[0])
            np.testing.assert_array_equal(d, kept)
        xi[damping] = 0.3
        project_estimates(xi, cfg.gains)
        assert xi[damping] == 0.0
    off_cfg = LawConfig(adaptation="ls")
    xi[damping] = 0.3
    project_estimates(xi, off_cfg.gains)
    assert xi[damping] == 0.3
    with pytest.raises(InputError, match="serves the least-squares identifier"):
        LawConfig(ls_damping_bound=True)


def test_estimates_outside_the_set_are_brought_onto_its_boundary_and_inside_ones_left(rng):
    from jsbadapt.law import project_estimates
    for _ in range(20):
        cfg, rows = _constrained(rng)
        a, b = rows[0, :7], rows[0, 7]
        xi = initial_state(rng.normal(size=7))
        xi[WUH] += a * (b - 0.5 - a @ xi[WUH]) / (a @ a)    # slack -0.5
        before = xi.copy()
        project_estimates(xi, cfg.gains)
        assert abs(a @ xi[WUH] - b) < 1e-12
        step = xi[WUH] - before[WUH]           # along L3^-1 a: the adaptation gain's metric, as the update's
        np.testing.assert_allclose(step / np.linalg.norm(step), (a / cfg.L3) / np.linalg.norm(a / cfg.L3), atol=1e-9)
        np.testing.assert_array_equal(xi[:WUH.start], before[:WUH.start])
        inside = before.copy()
        inside[WUH] += a * 1.0 / (a @ a)                    # slack +0.5
        kept = inside.copy()
        project_estimates(kept, cfg.gains)
        np.testing.assert_array_equal(kept, inside)


def test_the_constraint_aware_law_reports_the_raw_virtual_control_and_its_compensated_errors(f16_sets, rng):
    # Farrell et al.: omega_d is Eq. 13's (the filter's input, the paper's law's), the reported s and
    # omega_t are the compensated z1 = s - chi1 and z2 = omega - omega_c - chi2
    from jsbadapt.law import CF_CHI1, CF_CHI2, CF_WC, XI_CFB_SIZE, LawConfig, law
    from jsbadapt.model import trim_state
    from jsbadapt.outputs import output_set
    ps = f16_sets["FC1"]
    out = output_set("phi-alpha-beta")
    plain, filtered = LawConfig(), LawConfig(command_filter=True)
    for _ in range(10):
        x = trim_state(ps) + rng.normal(0, 0.02, 7)
        xi = initial_state(ps.wu, 1.0, command_filter=True)
        xi[:XI_SIZE] += rng.normal(0, 0.01, XI_SIZE)
        xi[XI_SIZE:XI_CFB_SIZE] = rng.normal(0, 0.01, XI_CFB_SIZE - XI_SIZE)
        command = np.array([out.y(x) + rng.normal(0, 0.01, 3), rng.normal(0, 0.01, 3), np.zeros(3)])
        cf = law(x, xi, command, out, ps.known, filtered)
        pl = law(x, xi[:XI_SIZE], command, out, ps.known, plain)
        np.testing.assert_allclose(cf.omega_d, pl.omega_d, rtol=1e-12)
        np.testing.assert_allclose(cf.e, pl.e, rtol=1e-12)
        np.testing.assert_allclose(cf.s, pl.s - xi[CF_CHI1:CF_CHI1 + 3], rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(cf.omega_t, x[:3] - xi[CF_WC:CF_WC + 3] - xi[CF_CHI2:CF_CHI2 + 3], rtol=1e-12,
                                   atol=1e-15)


def test_the_law_runs_as_plain_python_with_the_jit_off(f16):
    # NUMBA_DISABLE_JIT=1 (debugging, mutation testing) runs the kernels as Python: the gains record
    # must read by name there too, and give the compiled law's numbers
    import json
    import os
    import subprocess
    import sys
    code = ("import json, numpy as np\nfrom jsbadapt import params\nfrom jsbadapt.law import LawConfig, initial_state, law\n"
            "from jsbadapt.model import trim_state\nfrom jsbadapt.outputs import output_set\n"
            f"ps = params.load({str(f16.params_path('FC1'))!r})\n"
            "x = trim_state(ps) + 0.01\nxi = initial_state(ps.wu)\ncmd = np.array([x[[5, 3, 4]] + 0.01, np.zeros(3), np.zeros(3)])\n"
            "print(json.dumps(law(x, xi, cmd, output_set('phi-alpha-beta'), ps.known, LawConfig()).u.tolist()))\n")
    got = {}
    for jit in ("0", "1"):
        res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             env={**os.environ, "NUMBA_DISABLE_JIT": jit})
        assert res.returncode == 0, res.stderr[-2000:]
        got[jit] = json.loads(res.stdout.splitlines()[-1])
    np.testing.assert_allclose(got["1"], got["0"], rtol=1e-12)


def _a_state(ps, rng, size=XI_SIZE):
    from jsbadapt.model import trim_state
    x = trim_state(ps) + rng.normal(0, 0.02, 7)
    xi = np.zeros(size)
    xi[:XI_SIZE] = initial_state(ps.wu, 1.0) + np.r_[rng.normal(0, 0.01, 19), np.zeros(7)]
    command = np.array([x[[5, 3, 4]] + rng.normal(0, 0.01, 3), rng.normal(0, 0.01, 3), np.zeros(3)])
    return x, xi, command


def test_sigma_modification_leaks_every_estimate_towards_its_reference(f16_sets, rng):
    # controller.md: xi_dot of each estimate gains -sigma (w_hat - w_ref)
    from jsbadapt.law import LawConfig, law
    from jsbadapt.outputs import output_set
    ps, out = f16_sets["FC1"], output_set("phi-alpha-beta")
    for _ in range(5):
        x, xi, command = _a_state(ps, rng)
        reference = xi[W1H.start:] + rng.normal(0, 0.5, 23)
        plain = law(x, xi, command, out, ps.known, LawConfig())
        leaky = law(x, xi, command, out, ps.known, LawConfig(sigma=0.3, sigma_reference=reference))
        leak = -0.3 * (xi[W1H.start:] - reference)
        np.testing.assert_allclose(leaky.xi_dot[W1H.start:W2H.stop] - plain.xi_dot[W1H.start:W2H.stop],
                                   leak[:W2H.stop - W1H.start], rtol=1e-9, atol=1e-12)
        # wuh's update is Eq. 25 at the law's own u (which the w1h leak moves through psi0d), less the leak
        u, ot, dal = leaky.u, leaky.omega_t, x[3] - ps.known.alpha0
        eq25 = np.array([u[0] * ot[0], u[0] * dal * ot[0], u[1] * ot[0], u[2] * ot[1], u[0] * ot[2],
                         u[0] * dal * ot[2], u[1] * ot[2]]) / 10.0
        np.testing.assert_allclose(leaky.xi_dot[WUH], eq25 + leak[WUH.start - W1H.start:], rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("own_wn", [0.0, 40.0])
def test_the_residual_cancelled_is_each_axis_own(f16_sets, rng, own_wn):
    # ls_residual: the rate loop's demand less lambda (omega_a - h_a - phif_a . theta_a), axis by
    # axis, so Dh (u with it - u without it) = -residual; with ls_residual_wn its own filters
    # (res_h, res_phif) at that bandwidth, which follow h_dot = -lambda h + lambda omega_a + psi0_a
    from jsbadapt.law import LS_H, LS_PHI, LS_RH, LS_RPHI, LS_SIZES, LS_THETA, XI_LS_SIZE, LawConfig, law
    from jsbadapt.model import D, psi0
    from jsbadapt.outputs import output_set
    ps, out = f16_sets["FC1"], output_set("phi-alpha-beta")
    for _ in range(5):
        x, xi, command = _a_state(ps, rng, XI_LS_SIZE)
        for o, n in ((LS_H, 3), (LS_PHI, 21), (LS_RH, 3), (LS_RPHI, 21)):
            xi[o:o + n] = rng.normal(0, 0.01, n)
        without = law(x, xi, command, out, ps.known, LawConfig(adaptation="ls", ls_residual=0.0, ls_residual_wn=own_wn))
        with_it = law(x, xi, command, out, ps.known, LawConfig(adaptation="ls", ls_residual=1.0, ls_residual_wn=own_wn))
        cfg = LawConfig(adaptation="ls")
        lam, h, phif = (own_wn, LS_RH, LS_RPHI) if own_wn else (cfg.ls_filter, LS_H, LS_PHI)
        want, off = np.empty(3), 0
        for a, n in enumerate(LS_SIZES):
            want[a] = lam * (x[a] - xi[h + a] - xi[phif + off:phif + off + n] @ xi[LS_THETA[off:off + n]])
            off += n
        np.testing.assert_allclose(D(x, xi[WUH], ps.known) @ (with_it.u - without.u), -want, rtol=1e-9, atol=1e-12)
        rh_dot = with_it.xi_dot[LS_RH:LS_RH + 3]
        np.testing.assert_allclose(rh_dot, -own_wn * xi[LS_RH:LS_RH + 3] + own_wn * x[:3] + psi0(x, ps.known)
                                   if own_wn else 0.0, rtol=1e-9, atol=1e-12)

@pytest.mark.parametrize("outputs", ["phi-alpha-beta", "phi-theta-beta"])
def test_the_output_residual_is_cancelled_in_the_virtual_control_within_its_bound(f16_sets, rng, outputs):
    # ls_output_residual: omega_d's demand on y_dot less lambda (y - z), y dalpha and beta, held within
    # ls_output_residual_max_deg_s and rising linearly over the law's first OUTPUT_RESIDUAL_RAMP_S, so
    # B (omega_d with it - omega_d without) = -(0, dalpha's, beta's) (alpha's only where alpha is an
    # output); z follows z_dot = f0 + w1h y + lambda (y - z)
    from jsbadapt.law import LS_ORES, LS_T, OUTPUT_RESIDUAL_RAMP_S, XI_LS_SIZE, LawConfig, law
    from jsbadapt.model import F0
    from jsbadapt.outputs import output_set
    ps, out = f16_sets["FC1"], output_set(outputs)
    k, lam, cap = ps.known, 10.0, np.radians(0.2)
    clipped = []
    for _ in range(8):
        x, xi, command = _a_state(ps, rng, XI_LS_SIZE)
        xi[LS_ORES:LS_ORES + 2] = np.array([x[3] - k.alpha0, x[4]]) + rng.normal(0, 3e-4, 2)
        xi[LS_T] = rng.uniform(0.0, 2.0 * OUTPUT_RESIDUAL_RAMP_S)
        without = law(x, xi, command, out, k, LawConfig(adaptation="ls"))
        with_it = law(x, xi, command, out, k, LawConfig(adaptation="ls", ls_output_residual=1.0,
                                                         ls_output_residual_wn=lam, ls_output_residual_max_deg_s=0.2))
        raw = lam * (np.array([x[3] - k.alpha0, x[4]]) - xi[LS_ORES:LS_ORES + 2])
        want = np.r_[0.0, raw[0] if outputs == "phi-alpha-beta" else 0.0, raw[1]].clip(-cap, cap) \
            * min(1.0, xi[LS_T] / OUTPUT_RESIDUAL_RAMP_S)
        np.testing.assert_allclose(out.B(x, k) @ (with_it.omega_d - without.omega_d), -want, rtol=1e-9, atol=1e-12)
        f0 = F0(x, k)
        np.testing.assert_allclose(with_it.xi_dot[LS_ORES:LS_ORES + 2],
                                   f0[:2] + xi[3:5] * np.array([x[3] - k.alpha0, x[4]]) + raw, rtol=1e-9, atol=1e-12)
        clipped.append(abs(raw[1]) > cap)
    assert 0 < sum(clipped) < len(clipped)      # the bound acted in some states, not in others


def test_the_predictor_horizon_is_bounded(f16_sets):
    from jsbadapt.errors import InputError
    from jsbadapt.law import LawConfig
    assert LawConfig(adaptation="ls", predict_s=0.1).predict_s == 0.1
    with pytest.raises(InputError, match="predict_s must be between 0 and 0.1 s"):
        LawConfig(adaptation="ls", predict_s=0.11)


def test_the_identifiers_latency_is_bounded_by_its_register():
    # at most LS_LATENCY_STEPS - 1 law steps at the loop rate, once the loop rate is set; the
    # case's sensor delay sets it: 20 ms at the default 1 kHz is 20 steps
    from jsbadapt.case import Case, prepare
    from jsbadapt.errors import InputError
    from jsbadapt.law import LS_LATENCY_STEPS, LawConfig
    top = LS_LATENCY_STEPS - 1
    assert LawConfig(adaptation="ls", actuator_wn=1000.0, ls_latency_s=top / 1000.0).gains[0]["latency_steps"] == top
    for rate, bad in ((1000.0, top / 1000.0 + 1e-6), (100.0, 0.1 + 1e-6), (100.0, -0.001), (100.0, float("nan"))):
        with pytest.raises(InputError, match=f"ls_latency_s must be between 0 and 0.1 s and at most {top} law steps"):
            LawConfig(adaptation="ls", actuator_wn=rate, ls_latency_s=bad)
    assert LawConfig(adaptation="ls", ls_latency_s=0.1).ls_latency_s == 0.1     # no loop rate yet: steps bounded later
    with pytest.raises(InputError, match="serves the least-squares law"):
        LawConfig(ls_latency_s=0.01)
    law = prepare(Case(maneuver="paper-fig3", sensor_delay_s=0.02)).law
    assert law.actuator_wn == 1000.0 and law.gains[0]["latency_steps"] == 20


@pytest.mark.parametrize("options, message", [
    ({"c11": 0.0}, "gain c11 must be positive and finite"),
    ({"c11": float("nan")}, "gain c11 must be positive and finite"),
    ({"c11": -12.726}, "gain c11 must be positive and finite"),
    ({"c22": -5.0}, "gain c22 must be positive and finite"),
    ({"c11": [1.0, 2.0, 3.0], "command_filter": True}, "takes one c11 and one c22"),
    ({"c22": [1.0, 2.0, 3.0], "command_filter": True}, "takes one c11 and one c22"),
    ({"u_upper": 0.0}, "u_lower < 0 < u_upper"),
    ({"u_lower": 0.0}, "u_lower < 0 < u_upper"),
    ({"u_rate": 0.0}, "u_rate"),
    ({"filter_wn": -300.0}, "filter_wn, filter_zeta and actuator_wn must be positive"),
    ({"filter_wn": 0.0}, "filter_wn, filter_zeta and actuator_wn must be positive"),
    ({"adaptation": "ls", "command_filter": True}, "flies the law without the command filter"),
    ({"ls_w1": True}, "ls_w1 .* serves the least-squares adaptation"),
    ({"adaptation": "ls", "ls_residual_wn": -1.0}, "ls_residual_wn must be a non-negative number"),
    ({"c11": 5.0, "c11_large": 6.0, "s_knee_deg": 0.1}, "0 < c11_large <= c11"),
    ({"s_knee_deg": -0.1}, "s_knee_deg >= 0"),
    ({"command_filter": True, "s_knee_deg": 0.1}, "takes the linear output loop"),
    ({"adaptation": "ls", "z_alpha_range": (-1.0, -2.0)}, "z_alpha_range: a lower and a higher bound"),
    ({"adaptation": "ls", "ls_output_residual": 1.5}, "ls_output_residual 1 or 2 shares in \\[0, 1\\]"),
    ({"adaptation": "ls", "ls_output_residual_wn": 0.0}, "ls_output_residual_wn > 0"),
    ({"adaptation": "ls", "ls_output_residual_max_deg_s": 0.0}, "ls_output_residual_max_deg_s: 1 or 2 values > 0"),
    ({"ls_output_residual": 1.0}, "the output residual .* serves the least-squares law"),
    ({"omega_max": 0.0}, "omega_max, omegadot_max, u_rate and allocation_weights positive"),
    ({"filter_zeta": 0.0}, "filter_wn, filter_zeta and actuator_wn must be positive"),
    ({"actuator_wn": -100.0}, "filter_wn, filter_zeta and actuator_wn must be positive"),
    ({"predict_s": 0.01}, "the state predictor .* serves the least-squares law"),
    ({"adaptation": "ls", "ls_p0": 0.0}, "least squares: ls_filter, ls_p0 > 0"),
    ({"adaptation": "ls", "ls_w1_highpass": -1.0}, "z_alpha's identifier: ls_w1_p0, ls_w1_kappa > 0, ls_w1_highpass >= 0"),
    ({"adaptation": "ls", "excitation_s": 0.0}, "identification input: .* excitation_s > 0"),
    ({"adaptation": "ls", "excitation_hz": (1.0, 2.0)}, "identification input: .* excitation_hz 3 frequencies > 0"),
    ({"excitation_deg": 0.5}, "serves the least-squares"),
    ({"adaptation": "ls", "ls_beta_p0": 0.0}, "ls_beta_p0 must be a positive covariance below ls_pmax"),
    ({"adaptation": "ls", "ls_yaw_control_p0": 2e9}, "ls_yaw_control_p0 must be a positive covariance below ls_pmax"),
    ({"allocation_weights": float("inf")}, "omega_max, omegadot_max, u_rate and allocation_weights positive"),
    ({"c11": 2e4}, "gain c11 must be at most 10000"),
    ({"actuator_wn": 0.0}, "filter_wn, filter_zeta and actuator_wn must be positive"),
    ({"omegadot_max": 0.0}, "omega_max, omegadot_max, u_rate and allocation_weights positive"),
    ({"ls_residual": 0.5}, "the residual compensation .* uses the least-squares identifier's filters"),
    ({"constraints": np.zeros((1, 9))}, "constraints: at most .* finite rows of 7 coefficients and a bound"),
    ({"ls_fdm_steps": 2.5}, "ls_fdm_steps must be a whole number"),
    ({"adaptation": "ls", "ls_alpha_p0": -1.0}, "ls_alpha_p0 must be a positive covariance below ls_pmax"),
    ({"adaptation": "ls", "ls_residual": 1.5}, "ls_residual must be between 0 and 1"),
    ({"adaptation": "ls", "ls_kappa": (0.02, 0.04)}, "ls_kappa: one value, or one an axis"),
    ({"adaptation": "ls", "ls_kappa": "0.04"}, "ls_kappa: one value, or one an axis"),
    ({"adaptation": "ls", "ls_kappa": True}, "ls_kappa: one value, or one an axis"),
    ({"adaptation": "ls", "ls_kappa": [[0.04, 0.02, 0.02]]}, "ls_kappa: one value, or one an axis"),
    ({"adaptation": "ls", "ls_kappa": (0.02, -0.04, 0.02)}, "ls_kappa, ls_forgetting >= 0"),
])
def test_law_options_out_of_their_range_are_refused(options, message):
    from jsbadapt.errors import InputError
    from jsbadapt.law import LawConfig
    with pytest.raises(InputError, match=message):
        LawConfig(**options)


def test_the_identifiers_state_layout_and_start():
    # per axis h (3), phif (9 + 4 + 8) and P (9 x 9, 4 x 4, 8 x 8), ua (3), t, the high-pass states (3 + 21),
    # the residual estimator's filters (3 + 21), z_alpha's identifier (h, phif, P and their high-pass states),
    # the output residual's model (2), the hedge's chi1 and chi2 (3 + 3), the regressor's past deflections
    # (3 x LS_LATENCY_STEPS), the last three measured states (3 x 7), the noise estimate's clock, the
    # states' noise variances (7), the state estimator's prior (7) and its innovations' variance (7)
    from jsbadapt.law import LS_LATENCY_STEPS, LS_P_OFF, LS_SIZES, LS_W1P, XI_LS_SIZE
    assert XI_LS_SIZE == XI_SIZE + 3 + 21 + 81 + 16 + 64 + 3 + 1 + 3 + 21 + 3 + 21 + 5 + 2 + 3 + 3 + 3 * LS_LATENCY_STEPS + 21 + 1 + 7 + 7 + 7
    assert list(np.diff(LS_P_OFF)) == [81, 16]
    xi = initial_state(np.ones(7), 0.1, ls_p0=1e8)
    assert xi.shape == (XI_LS_SIZE,)
    for n, o in zip(LS_SIZES, LS_P_OFF):
        np.testing.assert_array_equal(xi[o:o + n * n].reshape(n, n), 1e8 * np.eye(n))
    assert xi[LS_W1P] == 1e8
    assert np.count_nonzero(xi[XI_SIZE:]) == sum(LS_SIZES) + 1  # the filters at rest, only P's diagonals


@pytest.mark.parametrize("option, names, share", [
    ("ls_beta_p0", ("l_beta", "l_delta_r", "n_beta"), 0.1),
    ("ls_yaw_control_p0", ("n_delta_a", "n_delta_r"), 0.3),
])
def test_the_derivatives_with_a_prior_of_their_own_start_at_their_own_covariance(option, names, share):
    # the option lands on the diagonal entries of the derivatives it names, by name, and nowhere
    # else; the identification rule gives them their share of the others' P0 (the sideslip
    # derivatives a tenth, the yaw control derivatives 0.3)
    from jsbadapt import law
    from jsbadapt.names import W2_NAMES, WU_NAMES
    places = law.LS_PRIORS[option]
    named = {law.W2H.start + W2_NAMES.index(n) if n in W2_NAMES else law.WUH.start + WU_NAMES.index(n) for n in names}
    assert {int(law.LS_THETA[law.LS_OFFSETS[a] + j]) for a, j in places} == named
    xi = initial_state(np.ones(7), 0.1, ls_p0=1e10, **{option: 2e9})
    plain = initial_state(np.ones(7), 0.1, ls_p0=1e10)
    changed = {int(i) for i in np.flatnonzero(xi != plain)}
    assert changed == {law.LS_P_OFF[a] + j * law.LS_SIZES[a] + j for a, j in places}
    assert np.all(xi[sorted(changed)] == 2e9)
    rule = law.identification_input(100.0, np.radians([80.0, 120.0, 60.0]))
    assert rule[option] == pytest.approx(share * law.IDENTIFICATION_P0)


def test_the_identification_input_is_a_windowed_sine_per_surface_the_rudders_a_cosine():
    # a_i sin(2 pi f_i t) sin^2(pi t / T) for t < T (the rudder's cos), nothing after
    import math
    from jsbadapt.law import LawConfig, _excited
    f = np.array([9.0, 7.0, 5.0])
    g = LawConfig(adaptation="ls", excitation_deg=[1.0, 2.0, 3.0], excitation_s=2.0, excitation_hz=f).gains[0]
    for t in (0.01, 0.37, 1.5):
        wave = np.array([np.sin(2 * np.pi * f[0] * t), np.cos(2 * np.pi * f[1] * t), np.sin(2 * np.pi * f[2] * t)])
        want = np.radians([1.0, 2.0, 3.0]) * wave * math.sin(math.pi * t / 2) ** 2
        np.testing.assert_allclose(_excited((0.1, 0.2, 0.3), t, g), np.array([0.1, 0.2, 0.3]) + want, rtol=1e-12)
    assert _excited((0.1, 0.2, 0.3), 2.0, g) == (0.1, 0.2, 0.3)


def test_the_identification_rule_takes_a_share_of_each_rate_limit_at_eleven_samples_a_period():
    import math
    from jsbadapt.law import IDENTIFICATION_HZ, identification_input
    R = np.radians([80.0, 120.0, 60.0])                         # aileron, rudder, elevator
    for rate, want_hz in ((1000.0, IDENTIFICATION_HZ), (99.0, IDENTIFICATION_HZ), (98.0, 98.0 / 11),
                          (50.0, 50.0 / 11)):
        rule = identification_input(rate, R)
        f = np.array(rule["excitation_hz"])
        np.testing.assert_allclose(f, want_hz, rtol=1e-12)
        # the sine's peak rate a 2 pi f is 0.9 of each limit
        np.testing.assert_allclose(np.radians(rule["excitation_deg"]) * 2 * math.pi * f, 0.9 * R, rtol=1e-12)
    assert identification_input(49.9, R) == {}


def test_the_identification_rule_moves_no_output_by_more_than_its_response_bound(f16_sets):
    import math
    from jsbadapt.law import IDENTIFICATION_HZ, IDENTIFICATION_RESPONSE_DEG, identification_input
    R = np.radians([80.0, 120.0, 60.0])                         # aileron, rudder, elevator
    w = 2 * math.pi * IDENTIFICATION_HZ
    # the F-16's control power: every amplitude the rate limit's, as without it
    f16 = f16_sets["FC1"].wu[[0, 3, 6]]
    assert identification_input(100.0, R, f16)["excitation_deg"] == identification_input(100.0, R)["excitation_deg"]
    # a rudder six times as strong (the A-4's): its amplitude moves sideslip by the bound, the others
    # keep the rate limit's
    strong = f16 * np.array([1.0, 1.0, 6.0])                     # l_delta_a, m_delta_e, n_delta_r
    got = np.array(identification_input(100.0, R, strong)["excitation_deg"])
    free = np.array(identification_input(100.0, R)["excitation_deg"])
    assert got[1] < free[1]
    assert abs(strong[2]) * got[1] / w ** 2 == pytest.approx(IDENTIFICATION_RESPONSE_DEG[2], rel=1e-12)
    np.testing.assert_array_equal(got[[0, 2]], free[[0, 2]])


def test_at_50_hz_the_response_bound_holds_every_amplitude(f16_sets):
    # 4.5 Hz moves the outputs about (9 / 4.5)^3 as far as 9 Hz at the rate limits' amplitudes:
    # there the F-16's every surface is held to its output's bound
    import math
    from jsbadapt.law import IDENTIFICATION_RESPONSE_DEG, identification_input
    R = np.radians([80.0, 120.0, 60.0])                         # aileron, rudder, elevator
    f16 = f16_sets["FC1"].wu[[0, 3, 6]]                          # l_delta_a, m_delta_e, n_delta_r
    rule = identification_input(50.0, R, f16)
    w = 2 * math.pi * rule["excitation_hz"][0]
    moved = np.abs(f16[[0, 2, 1]]) * np.array(rule["excitation_deg"]) / w ** 2     # roll, yaw, pitch
    np.testing.assert_allclose(moved, np.array(IDENTIFICATION_RESPONSE_DEG)[[0, 2, 1]], rtol=1e-12)
    assert np.all(np.array(rule["excitation_deg"]) < np.array(identification_input(50.0, R)["excitation_deg"]))


def test_the_design_noise_rule_holds_the_noise_to_half_an_actuator_step():
    # (c11 + K0) c22 sigma / b = share x R / f, share 0.5 by default, where the rate-term cap does not bind
    import math
    from jsbadapt.law import modular_gains
    b, R = np.array([20.0, 15.0, 3.0]), np.radians([80.0, 120.0, 60.0])        # aileron, rudder, elevator
    g = modular_gains(100.0, 0.05, b, R)
    per_sample = (np.array(g["c11"]) + np.array(g["K0"])) * g["c22"] * math.radians(0.05) / b
    np.testing.assert_allclose(per_sample, 0.5 * R[[0, 2, 1]] / 100.0, rtol=1e-12)


def test_the_least_squares_law_with_the_command_filter_is_refused_whatever_string_names_it():
    from jsbadapt.errors import InputError
    from jsbadapt.law import LawConfig
    name = "".join(["l", "s"])          # as read from a file: equal to the literal "ls", not the same object
    with pytest.raises(InputError, match="least-squares"):
        LawConfig(adaptation=name, command_filter=True)


def test_a_negative_omegadot_max_is_refused():
    # the command filter's rate limit is a magnitude: below zero it is no limit at all
    from jsbadapt.errors import InputError
    from jsbadapt.law import LawConfig
    with pytest.raises(InputError, match="omegadot_max"):
        LawConfig(command_filter=True, omegadot_max=-50.0)


def test_each_body_rates_c22_damps_its_own_rate_error(f16_sets, rng):
    # Eq. 21: v = ... - C22 omega_t, u = Dh^-1 v, and nothing else in u depends on C22 (omega_d is
    # Eq. 13's, of s alone), so Dh (u' - u) = -(C22' - C22) omega_t channel by channel
    from jsbadapt.law import LawConfig, law
    from jsbadapt.model import D
    from jsbadapt.outputs import output_set
    ps, out = f16_sets["FC1"], output_set("phi-alpha-beta")
    base, per_rate = np.array([5.0, 5.0, 5.0]), np.array([3.0, 7.0, 11.0])
    for _ in range(5):
        x, xi, command = _a_state(ps, rng)
        a = law(x, xi, command, out, ps.known, LawConfig(c22=base))
        b = law(x, xi, command, out, ps.known, LawConfig(c22=per_rate))
        np.testing.assert_allclose(D(x, xi[WUH], ps.known) @ (b.u - a.u), -(per_rate - base) * a.omega_t,
                                   rtol=1e-9, atol=1e-12)


def test_the_design_noise_rules_rate_loop_is_a_seventh_of_the_sample_rate_at_most_8():
    # modular_gains' docstring: c22 = min(8, 0.15 rate_hz), the fastest pole at 0.15 x the sample
    # rate (Hz) where a sampled and held law loses little phase
    from jsbadapt.law import modular_gains
    b, R = np.array([20.0, 15.0, 3.0]), np.radians([80.0, 120.0, 60.0])
    got = [modular_gains(f, 0.05, b, R)["c22"] for f in (20.0, 50.0, 100.0, 1000.0)]
    np.testing.assert_allclose(got, [3.0, 7.5, 8.0, 8.0], rtol=1e-12)


@pytest.mark.parametrize("command_filter", [False, True])
def test_a_near_singular_Dh_is_refused_not_inverted(f16_sets, rng, command_filter):
    # the yaw effectiveness estimates those of roll, n_delta_r 1e-6 off: Dh's roll and yaw rows
    # (l_delta_a + l_alpha_delta_a dalpha, l_delta_r, 0) and (n_..., n_delta_r, 0) nearly parallel,
    # det Dh = -m_delta_e (l_a n_delta_r - l_delta_r n_a) near 0: a Hadamard ratio far below 0.1
    from jsbadapt.law import XI_CFB_SIZE, LawConfig, SingularityError, hadamard_ratio, law
    from jsbadapt.model import D
    from jsbadapt.outputs import output_set
    ps, out = f16_sets["FC1"], output_set("phi-alpha-beta")
    x, xi, command = _a_state(ps, rng, XI_CFB_SIZE if command_filter else XI_SIZE)
    xi[WUH.start + 4:WUH.stop] = xi[WUH.start:WUH.start + 3] * (1.0, 1.0, 1.0 + 1e-6)
    assert hadamard_ratio(D(x, xi[WUH], ps.known)) < 1e-5
    with pytest.raises(SingularityError, match="Dh is singular"):
        law(x, xi, command, out, ps.known, LawConfig(command_filter=command_filter))


def test_the_command_filtered_lyapunov_function_falls_by_its_damping(f16_sets, rng):
    # Farrell et al. 2009 on the design model: with w_t = w - w_hat, z1_dot = -c11 z1 + B z2 + Phi w1_t
    # and z2_dot = -c22 z2 - B' z1 + psi1 w2_t + Psi_u(u) wu_t, so the updates Phi' z1 / L1, psi1' z2 / L2,
    # Psi_u' z2 / L3 make V = (z1'z1 + z2'z2 + w_t' L w_t) / 2 fall by V_dot = -c11 z1'z1 - c22 z2'z2
    # (the cross terms and the parameter errors cancel). z1_dot from the outputs' rate along the
    # plant's x_dot (central differences of y), z2_dot from its body accelerations, the filters' rates
    # and the updates from xi_dot
    from jsbadapt.law import CF_CHI1, CF_CHI2, CF_WC, XI_CFB_SIZE, LawConfig, law
    from jsbadapt.outputs import output_set
    from jsbadapt.surrogate import SurrogatePlant
    ps = f16_sets["FC1"]
    plant, k = SurrogatePlant(ps, design=True), ps.known
    cfg = LawConfig(command_filter=True, L1=[3.0, 7.0], L2=rng.uniform(2.0, 20.0, 14), L3=rng.uniform(2.0, 20.0, 7))
    L = np.r_[cfg.L1, cfg.L2, cfg.L3]
    w = np.r_[ps.w1, ps.w2, ps.wu]
    for name in ("phi-alpha-beta", "phi-theta-beta"):
        out = output_set(name)
        for _ in range(5):
            x, xi, command = _a_state(ps, rng, XI_CFB_SIZE)
            xi[W1H.start:WUH.stop] = w * rng.uniform(0.5, 1.5, 23)
            xi[XI_SIZE:] = rng.normal(0, 0.01, XI_CFB_SIZE - XI_SIZE)
            lo = law(x, xi, command, out, k, cfg)
            xd = plant.xdot(x, lo.u)
            h = 1e-6
            ydot = (out.y(x + h * xd) - out.y(x - h * xd)) / (2 * h)
            z1_dot = ydot - command[1] + cfg.K0 * lo.xi_dot[XS] - lo.xi_dot[CF_CHI1:CF_CHI1 + 3]
            z2_dot = xd[:3] - lo.xi_dot[CF_WC:CF_WC + 3] - lo.xi_dot[CF_CHI2:CF_CHI2 + 3]
            terms = np.r_[lo.s * z1_dot, lo.omega_t * z2_dot,
                          -L * (w - xi[W1H.start:WUH.stop]) * lo.xi_dot[W1H.start:WUH.stop]]
            want = -cfg.c11 * lo.s @ lo.s - cfg.c22 * lo.omega_t @ lo.omega_t
            assert abs(terms.sum() - want) < 1e-6 * np.abs(terms).sum(), name


def test_the_design_noise_rules_total_gain_is_capped_by_the_sample_rate():
    # modular_gains' docstring: c11 + K0 = min(5 + min(20, rate_hz / 5), the noise bound); at a
    # negligible noise the cap binds in every channel: 15 at 50 Hz, 25 from 100 Hz on
    from jsbadapt.law import modular_gains
    b, R = np.array([20.0, 15.0, 3.0]), np.radians([80.0, 120.0, 60.0])
    for f, cap in ((50.0, 15.0), (100.0, 25.0), (1000.0, 25.0)):
        g = modular_gains(f, 1e-9, b, R)
        np.testing.assert_allclose(np.add(g["c11"], g["K0"]), cap, rtol=1e-12)


def test_z_alpha_identifier_takes_the_pitch_axis_normalisation_unless_given_its_own():
    from jsbadapt.law import LawConfig
    g = LawConfig(adaptation="ls", ls_kappa=(0.01, 0.04, 0.3)).gains[0]
    np.testing.assert_array_equal(g["ls_kappa"], [0.01, 0.04, 0.3])
    assert g["w1_kappa"] == 0.04
    assert LawConfig(adaptation="ls", ls_kappa=(0.01, 0.04, 0.3), ls_w1_kappa=0.05).gains[0]["w1_kappa"] == 0.05


def test_a_constraint_row_across_axes_is_bad_input_for_the_least_squares_identifier():
    # its projection works in one axis's covariance: a row coupling the roll and yaw control
    # derivatives would be projected on one of them only, silently; the gradient law takes it
    from jsbadapt.errors import InputError
    from jsbadapt.law import LawConfig
    from jsbadapt.params import WU_NAMES
    row = np.zeros(8)
    row[WU_NAMES.index("l_delta_r")], row[WU_NAMES.index("n_delta_r")] = 1.0, -1.0
    with pytest.raises(InputError, match=r"row 0 \(l_delta_r, n_delta_r\) spans several axes"):
        LawConfig(adaptation="ls", constraints=row[None])
    assert LawConfig(adaptation="lyapunov", constraints=row[None]).gains["n_constraints"][0] == 1
    one = np.zeros(8)
    one[WU_NAMES.index("l_delta_a")], one[WU_NAMES.index("l_alpha_delta_a")] = 1.0, 0.2
    assert LawConfig(adaptation="ls", constraints=one[None]).gains["n_constraints"][0] == 1
