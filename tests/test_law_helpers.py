"""The law's small 3 x 3 array helpers against numpy's linear algebra on random matrices.

``hadamard_ratio`` is |det M| / prod(row norms) (its docstring; numpy's det and norms here), and
``_inv3`` the inverse (numpy's inv). Random dense matrices, so that every entry takes part.
"""

import numpy as np

from jsbadapt.law import _inv3, hadamard_ratio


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
