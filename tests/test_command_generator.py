"""The command generator of Eq. 5 against the cubic's own solution, not against its companion matrix.

(D^3 + a2 D^2 + a1 D + a0)(yc - ystar) = 0 with distinct poles p_i has the modal solution
e(t) = yc(t) - ystar = sum_i c_i exp(p_i t), so (e, e', e'')(t) = V diag(exp(p t)) V^-1 (e, e', e'')(0)
with the Vandermonde matrix V[k, i] = p_i^k. That is an independent route to the exact step
(``discretised``) and to the state derivative (``derivative``): no companion matrix, no expm.
The coefficients are numpy's expansion of the poles (``np.poly``), not the module's.
"""

import numpy as np
import pytest

from jsbadapt import command
from jsbadapt.errors import InputError

# the paper's poles (Sec. VI), a set of three real poles and one with a fast pair
POLE_SETS = [(-1.5, -1.5 + 1.06j, -1.5 - 1.06j), (-0.7, -2.0, -3.5), (-4.0, -0.8 + 2.5j, -0.8 - 2.5j)]


def cubic(poles):
    """(a0, a1, a2) of prod (s - p_i), by numpy."""
    c = np.poly(np.asarray(poles, complex)).real      # [1, a2, a1, a0]
    return np.array([c[3], c[2], c[1]])


def modal_step(poles, z, ystar, t):
    """z(t) (3, 3) from z(0) = z under a constant ystar (3,), by the modal solution."""
    p = np.asarray(poles, complex)
    V = np.vander(p, 3, increasing=True).T            # V[k, i] = p_i^k
    e0 = np.array(z, complex)
    e0[0] -= ystar
    e = V @ np.diag(np.exp(p * t)) @ np.linalg.solve(V, e0)
    assert np.abs(e.imag).max() < 1e-12 * max(1.0, np.abs(e).max())
    out = e.real
    out[0] += ystar
    return out


def modal_rate(poles, z, ystar):
    """dz/dt (3, 3) at z: V diag(p) V^-1 (z - (ystar, 0, 0))."""
    p = np.asarray(poles, complex)
    V = np.vander(p, 3, increasing=True).T
    e0 = np.array(z, complex)
    e0[0] -= ystar
    return (V @ np.diag(p) @ np.linalg.solve(V, e0)).real


@pytest.mark.parametrize("poles", POLE_SETS)
@pytest.mark.parametrize("dt", [1 / 120, 0.02, 0.3])
def test_the_exact_step_is_the_cubics_solution(poles, dt, rng):
    Ad, Bd = command.discretised(cubic(poles), dt)
    assert Ad.shape == (3, 3) and Bd.shape == (3,)
    for _ in range(5):
        z, ystar = rng.normal(size=(3, 3)), rng.normal(size=3)
        got = Ad @ z + np.outer(Bd, ystar)       # the same (Ad, Bd) for each channel (column)
        np.testing.assert_allclose(got, modal_step(poles, z, ystar, dt), rtol=1e-11, atol=1e-13)


@pytest.mark.parametrize("poles", POLE_SETS)
def test_the_exact_step_rests_at_the_target_and_has_the_poles(poles):
    dt = 0.05
    Ad, Bd = command.discretised(cubic(poles), dt)
    # at rest on the target (yc = ystar, no derivatives) it stays there: Ad e1 + Bd = e1
    ystar = 0.7
    np.testing.assert_allclose(Ad @ np.array([ystar, 0.0, 0.0]) + Bd * ystar, [ystar, 0.0, 0.0], atol=1e-14)
    # a step of dt maps the continuous poles p to exp(p dt)
    got = np.sort_complex(np.linalg.eigvals(Ad))
    np.testing.assert_allclose(got, np.sort_complex(np.exp(np.asarray(poles) * dt)), rtol=1e-10)


@pytest.mark.parametrize("poles", POLE_SETS)
def test_the_derivative_is_the_cubics(poles, rng):
    a = cubic(poles)
    for _ in range(10):
        z, ystar = rng.normal(size=(3, 3)), rng.normal(size=3)
        got = command.derivative(z, ystar, a)
        assert got.shape == (3, 3)
        np.testing.assert_allclose(got, modal_rate(poles, z, ystar), rtol=1e-11, atol=1e-13)


def test_the_generator_starts_at_rest():
    y0 = np.array([0.1, -0.2, 0.3])
    np.testing.assert_array_equal(command.at_rest(y0), [y0, [0.0] * 3, [0.0] * 3])


@pytest.mark.parametrize("poles", POLE_SETS)
def test_the_coefficients_are_the_expanded_cubic(poles):
    np.testing.assert_allclose(command.coefficients(poles), cubic(poles), rtol=1e-13)


def test_any_stable_poles_are_accepted():
    # stable means a negative real part, however slow: -0.1 is as valid as -1.5
    np.testing.assert_allclose(command.coefficients((-0.1, -0.2 + 0.3j, -0.2 - 0.3j)),
                               cubic((-0.1, -0.2 + 0.3j, -0.2 - 0.3j)), rtol=1e-13)


@pytest.mark.parametrize("poles,why", [
    ((-1.0, -2.0), "needs 3 poles"),
    ((-1.0, -2.0, -3.0, -4.0), "needs 3 poles"),
    ((-1.0, -2.0, 0.0), "negative real parts"),
    ((-1.0, 0.5 + 1j, 0.5 - 1j), "negative real parts"),
    ((-1.0, -2.0 + 1j, -2.0 + 1j), "conjugate pairs"),
])
def test_bad_poles_are_refused(poles, why):
    with pytest.raises(InputError, match=why):
        command.coefficients(poles)
