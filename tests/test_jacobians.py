"""The Jacobians and regressors the law uses, against central finite differences and the model."""

import numpy as np
import pytest

from jsbadapt import model
from jsbadapt.law import LawConfig, initial_state, law
from jsbadapt.outputs import OUTPUT_SETS, output_set


def random_state(rng, k):
    return np.array([*rng.uniform(-2, 2, 3), k.alpha0 + rng.uniform(-0.1, 0.3), rng.uniform(-0.1, 0.1),
                     rng.uniform(-np.pi, np.pi), rng.uniform(-1.0, 1.0)])


def central_jacobian(f, x, h=1e-6):
    """d f / d x1 (x1 = x[3:7]) by central differences."""
    cols = []
    for j in range(4):
        dx = np.zeros(7)
        dx[3 + j] = h
        cols.append((f(x + dx) - f(x - dx)) / (2 * h))
    return np.column_stack(cols)


@pytest.mark.parametrize("name", sorted(OUTPUT_SETS))
def test_jacobians_match_finite_differences(name, rng, f16_sets):
    out = output_set(name)
    k = f16_sets["FC1"].known
    for _ in range(20):
        x = random_state(rng, k)
        od, w1h = rng.normal(size=3), rng.normal(size=2)
        np.testing.assert_allclose(out.jac_B(x, od, k), central_jacobian(lambda z: out.B(z, k) @ od, x),
                                   rtol=1e-6, atol=1e-8)
        np.testing.assert_allclose(out.jac_Phi(x, w1h, k), central_jacobian(lambda z: out.Phi(z, k) @ w1h, x),
                                   rtol=1e-6, atol=1e-8)
        np.testing.assert_allclose(out.jac_Phi0(x, k), central_jacobian(lambda z: out.Phi0(z, k), x),
                                   rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize("name", sorted(OUTPUT_SETS))
def test_output_derivative_is_the_model_kinematics(name, rng, f16_sets):
    """ydot = Phi0 + Phi w1 + B omega must equal C (F0 + F1 w1) of the design model."""
    out = output_set(name)
    ps = f16_sets["FC2"]
    k = ps.known
    for _ in range(20):
        x = random_state(rng, k)
        lhs = out.Phi0(x, k) + out.Phi(x, k) @ ps.w1 + out.B(x, k) @ x[0:3]
        rhs = out.C @ (model.F0(x, k) + model.F1(x, k) @ ps.w1)
        np.testing.assert_allclose(lhs, rhs, rtol=1e-12, atol=1e-12)


def test_control_regressor_reproduces_D(rng, f16_sets):
    ps = f16_sets["FC1"]
    k = ps.known
    for _ in range(20):
        x, u, wu = random_state(rng, k), rng.normal(size=3), rng.normal(size=7)
        np.testing.assert_allclose(model.D(x, wu, k) @ u, model.Psi_u(x, u, k) @ wu, rtol=1e-12, atol=1e-12)


# the laws whose omega_d derivative is checked: LawConfig's options, and the identifier's P0 (None:
# the paper's law state); any state, however near singular
LAWS = {"paper": ({"singular_tol": 1e-9}, None),
        "least squares, the sideslip's damping kept": ({"adaptation": "ls", "ls_keep_damping": True, "ls_w1": False,
                                                        "singular_tol": 1e-9}, 1e3)}


@pytest.mark.parametrize("law_name", sorted(LAWS))
@pytest.mark.parametrize("name", sorted(OUTPUT_SETS))
def test_omega_d_derivative_is_psi0d_minus_psi1d_w1(name, law_name, rng, f16_sets):
    """The law's analytic omega_d_dot = psi0d - psi1d w1 (Eq. 16-17) against a central difference.

    State, law state and command generator are moved by +-h along their own derivatives on the
    design model, whose true w1 the analytic form takes. With ``ls_keep_damping`` the sideslip
    loop's gain on s grows by -y_beta_hat (drawn damping), and the derivative carries that gain's own
    rate (y_beta_hat's, Eq. 21's).
    """
    options, ls_p0 = LAWS[law_name]
    ps = f16_sets["FC1"].design_model()
    k, out, cfg = ps.known, output_set(name), LawConfig(**options)
    a = np.array([5.0604, 7.8736, 4.5])
    for _ in range(10):
        x = random_state(rng, k)
        x[6] = rng.uniform(-0.5, 0.5)
        xi = initial_state(ps.wu, rng.uniform(0.3, 1.5), ls_p0=ls_p0)
        xi[0:3] = rng.normal(scale=1e-3, size=3)
        xi[3:19] = rng.normal(scale=0.5, size=16)
        if cfg.ls_keep_damping:
            xi[4] = rng.uniform(-1.0, -0.2)         # a damping y_beta_hat: the gain given back is |y_beta_hat|
        zc = rng.normal(scale=0.2, size=(3, 3))
        ystar = rng.normal(scale=0.3, size=3)
        lo = law(x, xi, zc, out, k, cfg)
        if cfg.ls_keep_damping:
            assert abs(lo.xi_dot[4]) > 1e-6         # y_beta_hat moves: its rate is in the derivative
        xdot = model.xdot(x, lo.u, ps, k)
        zdot = np.array([zc[1], zc[2], -a[2] * zc[2] - a[1] * zc[1] - a[0] * (zc[0] - ystar)])
        h = 1e-6
        od = [law(x + s * h * xdot, xi + s * h * lo.xi_dot, zc + s * h * zdot, out, k, cfg).omega_d for s in (1, -1)]
        numeric = (od[0] - od[1]) / (2 * h)
        analytic = lo.psi0d - lo.psi1d @ ps.w1
        np.testing.assert_allclose(analytic, numeric, rtol=1e-5, atol=1e-7 * np.abs(numeric).max())


def test_the_sideslips_damping_given_back_is_minus_y_beta_hats_on_s_and_none_where_it_would_not_damp(f16_sets):
    # omega_d = B^-1 a (Eq. 13): the kept damping changes a's sideslip row alone, by -|y_beta_hat| s_beta,
    # and by no more than its bound where y_beta_hat drifts
    ps = f16_sets["FC1"].design_model()
    k, out = ps.known, output_set("phi-alpha-beta")
    x = np.array([0.1, 0.05, -0.02, k.alpha0 + 0.05, 0.03, 0.2, 0.1])
    zc = np.zeros((3, 3))
    base = LawConfig(adaptation="ls", ls_w1=False)
    kept = LawConfig(adaptation="ls", ls_w1=False, ls_keep_damping=True)
    cap = 0.2 * kept.gains[0]["c22"][2]           # law.KEEP_DAMPING_SHARE of the sideslip's rate loop
    for y_beta_hat, given in ((-0.5, 0.5), (0.3, 0.0), (-100.0, cap)):
        xi = initial_state(ps.wu, 1.0, ls_p0=1e3)
        xi[4] = y_beta_hat
        lo, lk = law(x, xi, zc, out, k, base), law(x, xi, zc, out, k, kept)
        da = np.asarray(out.B(x, k)) @ (lk.omega_d - lo.omega_d)
        np.testing.assert_allclose(da, [0.0, 0.0, -given * lk.s[2]], atol=1e-12)
