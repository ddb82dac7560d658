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
