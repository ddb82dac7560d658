import os
import re
from pathlib import Path

import numpy as np
import pytest

from jsbadapt import params
from jsbadapt.aircraft import load_aircraft
from jsbadapt.cli import main


@pytest.fixture(scope="session")
def f16():
    return load_aircraft("f16")


@pytest.fixture(scope="session")
def f16_sets(f16):
    return {fc: params.load(f16.params_path(fc)) for fc in ("FC1", "FC2")}


@pytest.fixture(scope="session")
def f16_low_level(f16, tmp_path_factory):
    """The path of an F-16 whose FC2 meets the turbulence of the ground (:func:`aircraft_copies.low_level_turbulence`)."""
    import aircraft_copies
    return str(aircraft_copies.low_level_turbulence(f16, tmp_path_factory.mktemp("low-level")))


README = Path(__file__).resolve().parent.parent / "README.md"
ONBOARD_CALL = "jsbadapt.onboard("


def readme_api_examples() -> list[str]:
    """The Python blocks of the README's "Python API" section, in order."""
    text = README.read_text()
    section = text[text.index("## Python API"):]
    section = section[:section.index("\n## ", 1)]
    return re.findall(r"```python\n(.*?)```", section, re.S)


@pytest.fixture(scope="session")
def readme_onboarding(tmp_path_factory):
    """The README's onboarding example run once, in a folder of its own (the F-16 onboarded at FC1,
    which tests/test_onboard.py checks): its names after the run, and the folder."""
    import jsbadapt
    (code,) = [c for c in readme_api_examples() if ONBOARD_CALL in c]
    here, folder = os.getcwd(), tmp_path_factory.mktemp("readme-onboard")
    namespace = {"jsbadapt": jsbadapt}
    os.chdir(folder)
    try:
        exec(compile(code, str(README), "exec"), namespace)
    finally:
        os.chdir(here)
    return namespace, folder


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture
def cli(capsys):
    """Run the jsbadapt command in-process: (exit code, stdout, stderr)."""
    def run(*argv):
        rc = main([str(a) for a in argv])
        out, err = capsys.readouterr()
        return rc, out, err
    return run
