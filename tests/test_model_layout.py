"""Regressor layouts and the output sets against controller.md's written-out blocks, evaluated here
by hand in numpy (the spec at /work/shared/spec/controller.md, "The reduced-order model" and "The two
output sets"), and the small array helpers against numpy's own products.

The flight condition is made up on purpose: alpha0 != theta0 (a climbing trim), so that a cos(theta0)
where the spec has cos(alpha0) shows (at the F-16's level trims the two are equal), and every state
component nonzero, so that no entry is zero by accident.
"""

import math

import numpy as np
import pytest

from jsbadapt import model
from jsbadapt.model import _mtv, _mv
from jsbadapt.outputs import OUTPUT_SETS, output_set
from jsbadapt.params import known

ALPHA0, THETA0, G0_V = 0.06, 0.17, 0.037
K = known(0.71, 0.93, 0.08, ALPHA0, THETA0, G0_V)


def states(rng, n=20):
    for _ in range(n):
        yield np.array([*rng.uniform(-1.5, 1.5, 3), ALPHA0 + rng.uniform(-0.2, 0.3), rng.uniform(-0.2, 0.2),
                        rng.uniform(-1.2, 1.2), rng.uniform(-0.9, 0.9)])


def spec_blocks(x):
    """psi0, psi1 (3 x 14), the psi_q gravity term, F0 and F1 as controller.md writes them."""
    p, q, r, alpha, beta, phi, theta = x
    dal = alpha - ALPHA0
    grav = G0_V * (math.cos(theta) * math.cos(phi) - math.cos(THETA0))
    psi_p = [beta, p, q, r, beta * dal, r * dal]
    psi_q = [dal, q, grav - p * beta]
    psi_r = [beta, r, p, p * dal, q]
    psi1 = np.zeros((3, 14))
    psi1[0, :6], psi1[1, 6:9], psi1[2, 9:] = psi_p, psi_q, psi_r
    psi0 = np.array([-0.71 * q * r, 0.93 * p * r, -0.08 * p * q])
    F0 = np.array([q - p * beta + grav,
                   p * (math.sin(ALPHA0) + dal) - r * math.cos(ALPHA0) + G0_V * math.cos(theta) * math.sin(phi),
                   p + q * math.tan(theta) * math.sin(phi) + r * math.tan(theta) * math.cos(phi),
                   q * math.cos(phi) - r * math.sin(phi)])
    F1 = np.array([[dal, 0.0], [0.0, beta], [0.0, 0.0], [0.0, 0.0]])
    return psi0, psi1, F0, F1


def test_psi1_is_the_specs_block_diagonal(rng):
    for x in states(rng):
        _, psi1, _, _ = spec_blocks(x)
        got = model.psi1(x, K)
        assert got.shape == (3, 14)
        np.testing.assert_allclose(got, psi1, rtol=1e-14, atol=1e-15)


def test_psi1_w_is_psi1_times_w2(rng):
    # the tuple form the law's inner loop uses, against the spec's matrix times a random w2
    for x in states(rng):
        w2 = rng.normal(size=14)
        got = model.psi1_w_t(x, K, w2, model.trig_t(x, K))
        np.testing.assert_allclose(got, spec_blocks(x)[1] @ w2, rtol=1e-13, atol=1e-14)


def test_Psi_u_and_D_are_the_specs(rng):
    for x in states(rng):
        dal = x[3] - ALPHA0
        u, wu = rng.normal(size=3), rng.normal(size=7)
        da, dr, de = u
        want_Psi = np.zeros((3, 7))
        want_Psi[0, 0:3], want_Psi[1, 3], want_Psi[2, 4:7] = (da, da * dal, dr), de, (da, da * dal, dr)
        np.testing.assert_allclose(model.Psi_u(x, u, K), want_Psi, rtol=1e-14, atol=1e-15)
        want_D = np.array([[wu[0] + wu[1] * dal, wu[2], 0.0], [0.0, 0.0, wu[3]], [wu[4] + wu[5] * dal, wu[6], 0.0]])
        np.testing.assert_allclose(model.D(x, wu, K), want_D, rtol=1e-14, atol=1e-15)


def test_psi0_F0_F1_are_the_specs_kinematics(rng):
    for x in states(rng):
        psi0, _, F0, F1 = spec_blocks(x)
        np.testing.assert_allclose(model.psi0(x, K), psi0, rtol=1e-14, atol=1e-15)
        np.testing.assert_allclose(model.F0(x, K), F0, rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(model.F1(x, K), F1, rtol=1e-14, atol=1e-15)


def spec_output_set(name, x):
    """y, B, Phi, Phi0 of controller.md's "The two output sets"."""
    p, q, r, alpha, beta, phi, theta = x
    dal = alpha - ALPHA0
    sp, cp, tt = math.sin(phi), math.cos(phi), math.tan(theta)
    grav = G0_V * (math.cos(theta) * cp - math.cos(THETA0))
    gy = G0_V * math.cos(theta) * sp
    row3 = [math.sin(ALPHA0) + dal, 0.0, -math.cos(ALPHA0)]
    if name == "phi-alpha-beta":
        y = [phi, alpha, beta]
        B = [[1.0, tt * sp, tt * cp], [-beta, 1.0, 0.0], row3]
        Phi = [[0.0, 0.0], [dal, 0.0], [0.0, beta]]
        Phi0 = [0.0, grav, gy]
    else:
        y = [phi, theta, beta]
        B = [[1.0, tt * sp, tt * cp], [0.0, cp, -sp], row3]
        Phi = [[0.0, 0.0], [0.0, 0.0], [0.0, beta]]
        Phi0 = [0.0, 0.0, gy]
    return np.array(y), np.array(B), np.array(Phi), np.array(Phi0)


@pytest.mark.parametrize("name", sorted(OUTPUT_SETS))
def test_both_output_sets_are_the_specs(name, rng):
    out = output_set(name)
    for x in states(rng):
        y, B, Phi, Phi0 = spec_output_set(name, x)
        np.testing.assert_array_equal(out.y(x), y)
        np.testing.assert_allclose(out.B(x, K), B, rtol=1e-14, atol=1e-15)
        np.testing.assert_allclose(out.Phi(x, K), Phi, rtol=1e-14, atol=1e-15)
        np.testing.assert_allclose(out.Phi0(x, K), Phi0, rtol=1e-13, atol=1e-15)
        # y = C x1, x1 = (alpha, beta, phi, theta)
        np.testing.assert_array_equal(out.C @ x[3:7], y)
        # and the outputs' places in the full state x = (p, q, r, alpha, beta, phi, theta)
        np.testing.assert_array_equal(x[list(out.x_index)], y)


@pytest.mark.parametrize("name,second", [("phi-alpha-beta", ALPHA0), ("phi-theta-beta", THETA0)])
def test_trim_outputs_are_level_trim(name, second):
    # level trim: no roll, no sideslip, alpha = alpha0 and theta = theta0 (controller.md, the maneuvers)
    np.testing.assert_array_equal(output_set(name).trim_y(K), [0.0, second, 0.0])


@pytest.mark.parametrize("shape", [(3, 3), (3, 5), (5, 3), (1, 4), (7, 2)])
def test_the_small_products_are_numpys(shape, rng):
    for _ in range(5):
        A = rng.normal(size=shape)
        v, w = rng.normal(size=shape[1]), rng.normal(size=shape[0])
        got_v, got_w = _mv(A, v), _mtv(A, w)
        assert got_v.shape == (shape[0],) and got_w.shape == (shape[1],)
        np.testing.assert_allclose(got_v, A @ v, rtol=1e-13, atol=1e-14)
        np.testing.assert_allclose(got_w, A.T @ w, rtol=1e-13, atol=1e-14)


def test_an_unknown_output_set_is_bad_input_naming_the_known_ones():
    from jsbadapt.errors import InputError
    with pytest.raises(InputError, match="unknown output set 'phi-psi-beta' .known: phi-alpha-beta, phi-theta-beta"):
        output_set("phi-psi-beta")
