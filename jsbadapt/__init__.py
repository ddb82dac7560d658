"""jsbadapt: the adaptive backstepping flight controller of Singh and Steinberg flying JSBSim aircraft.

Modules, one responsibility each:

- ``names``       the Eq. 28 parameters' names
- ``params``      surrogate parameter sets (the Eq. 28 coefficients) and their TOML files
- ``model``       the Eq. 28 reduced-order model as regressor functions
- ``outputs``     the two output sets, (phi, alpha, beta) and (phi, theta, beta)
- ``law``         the adaptive law (Eq. 13-25) as a pure function
- ``command``     the command generator of Eq. 5
- ``maneuvers``   maneuver files and the built-in maneuvers
- ``aircraft``    aircraft files (the F-16's in ``data/aircraft/``)
- ``data_path``   where aircraft and maneuvers are found: the search path
- ``passthrough`` the JSBSim aircraft with its fly-by-wire replaced by direct surface actuators
- ``surrogate``   the Eq. 28 model as a plant
- ``jsbsim_plant`` the JSBSim aircraft as a plant
- ``identification`` least-squares identification of Eq. 28 from JSBSim
- ``runner``      closed-loop simulation of a plant under the law
- ``metrics``     e_max, u_max, p_max, saturation and the paper's figures
- ``comparison``  JSBSim against the surrogate
- ``onboarding``  an aircraft folder for a stock JSBSim model (``jsbadapt onboard``)
- ``margins``     loop-at-a-time margins of the law linearised about trim
- ``campaign``    campaigns; ``results_table`` their typed results table
- ``schemas``     one schema per file kind; ``files`` reading and writing them
- ``options``     the options of the command and the API, checked one way for both
- ``api``         the Python door: ``jsbadapt.fly``, ``compare``, ``batch``, ``identify``, ``onboard``
- ``cli``         the ``jsbadapt`` command, a thin layer over ``api``
- ``acmi``        runs as Tacview flight recordings
- ``envs``        Gymnasium environments (the optional extra ``gym``)
- ``kernel_cache`` keeps numba's cache of the compiled kernels consistent with their sources
"""

from . import kernel_cache

__version__ = "0.1.0"
kernel_cache.ensure_consistent()

from .api import batch, compare, fly, identify, onboard  # noqa: E402
from .errors import InputError  # noqa: E402

__all__ = ["fly", "compare", "batch", "identify", "onboard", "InputError", "__version__"]
