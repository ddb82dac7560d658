"""The law's small 3 x 3 array helpers against numpy's linear algebra on random matrices.

``hadamard_ratio`` is |det M| / prod(row norms) (its docstring; numpy's det and norms here), and
``_inv3`` the inverse (numpy's inv). Random dense matrices, so that every entry takes part.
"""

import numpy as np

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
