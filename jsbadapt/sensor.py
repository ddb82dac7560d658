"""The sampled law's sensor, one model for a flight (:mod:`jsbadapt.loop`) and for every
sub-environment of the vectorised environment (:mod:`jsbadapt.vector_env`).

At loop step n the law measures the state of step n - d (the initial state before step d), d the
delay in loop steps, plus white noise: the standard deviations (7,) times step n's draw of seven
standard normals from the sensor's own stream (:func:`stream`), one draw a step, in order.
"""

from __future__ import annotations

import numpy as np
from numba import njit


def stream(seed: int) -> np.random.Generator:
    """The sensor's noise stream for ``seed`` (``Case.sensor_seed``)."""
    return np.random.default_rng(seed)


def history(x0: np.ndarray, delay_steps: int) -> np.ndarray:
    """The sensor's memory before the first step: (delay_steps + 1, 7), every row the state ``x0``."""
    return np.tile(np.asarray(x0, float), (delay_steps + 1, 1))


@njit(cache=True, error_model="numpy", inline="always")      # inlined into the vectorised step
def measure_into(past, n, x, noise, draw, x_measured):
    """The measurement at step ``n`` into ``x_measured`` (7,): ``past`` (d + 1, 7), the last d + 1
    states by step modulo d + 1 (:func:`history` at first), takes ``x`` (7,: rad/s, rad) now; the
    state of step n - d plus ``noise`` (7,) standard deviations times ``draw`` (7,) standard normals."""
    m = past.shape[0]
    for i in range(7):
        past[n % m, i] = x[i]
    j = (n + 1) % m
    for i in range(7):
        x_measured[i] = past[j, i] + noise[i] * draw[i]
