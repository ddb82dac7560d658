"""A maneuver flown on the design model by classic RK4 with the law evaluated at every stage, for
tests that check a balance the law's outputs must satisfy at each step (the records of
:func:`jsbadapt.loop.simulate` keep the paper's 26 law states only)."""

import numpy as np

from jsbadapt import command
from jsbadapt.law import law


def rk4_flight(plant, m, out, k, cfg, x, xi, on_step, held=None, steps: int = 1500, h: float = 1e-3) -> None:
    """Fly maneuver ``m`` (its targets about ``out``'s trim outputs) on ``plant`` from state ``x`` and
    law state ``xi`` for ``steps`` RK4 steps of ``h`` s, calling ``on_step(x, xi, lo)`` with the law's
    output ``lo`` at each step's start. ``held`` maps the law's deflections (3,) to those the plant
    applies (default: as commanded)."""
    z = command.at_rest(out.y(x))
    starts, targets = m.schedule(out.trim_y(k))
    a = m.command_coefficients
    for n in range(steps):
        ystar = targets[np.searchsorted(starts, n * h + 0.5 * h, side="right") - 1]

        def f(x, xi, z):
            lo = law(x, xi, z, out, k, cfg)
            u = lo.u if held is None else held(lo.u)
            return (plant.xdot(x, u), lo.xi_dot, command.derivative(z, ystar, a)), lo
        k1, lo = f(x, xi, z)
        on_step(x, xi, lo)
        k2 = f(*(s + 0.5 * h * q for s, q in zip((x, xi, z), k1)))[0]
        k3 = f(*(s + 0.5 * h * q for s, q in zip((x, xi, z), k2)))[0]
        k4 = f(*(s + h * q for s, q in zip((x, xi, z), k3)))[0]
        x, xi, z = (s + h / 6 * (q1 + 2 * q2 + 2 * q3 + q4) for s, q1, q2, q3, q4 in zip((x, xi, z), k1, k2, k3, k4))
