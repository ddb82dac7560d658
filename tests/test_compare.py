"""An aircraft made from an Eq. 28 set: loads in stock JSBSim, flies as the surrogate does, and
identifies back to its set; and compare on the F-16."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from jsbadapt import params
from jsbadapt.aircraft import load_aircraft
from jsbadapt.identification import JSBSimEvaluator, identify
from jsbadapt.jsbsim_plant import JSBSimPlant
from jsbadapt.make_aircraft import make_aircraft

LOAD = """
import jsbsim, sys
from jsbadapt.aircraft import load_aircraft
from jsbadapt.passthrough import derived_model, stock_root
path, model = derived_model(load_aircraft(sys.argv[1]))
root = stock_root()
fdm = jsbsim.FGFDMExec(str(root), None)
fdm.set_aircraft_path(str(path)); fdm.set_engine_path(str(root / "engine")); fdm.set_systems_path(str(root / "systems"))
print("LOADED", fdm.load_model(model))
"""


@pytest.fixture(scope="module")
def eq28(tmp_path_factory, f16):
    return make_aircraft(f16.params_path("FC1"), tmp_path_factory.mktemp("ac") / "eq28-fc1")


def test_generated_aircraft_loads_without_warnings_and_trims(eq28, f16_sets):
    env = dict(os.environ, JSBSIM_DEBUG="1")     # JSBSim's normal start-up messages, warnings included
    res = subprocess.run([sys.executable, "-c", LOAD, str(eq28)], capture_output=True, text=True, env=env)
    text = res.stdout + res.stderr
    assert "LOADED True" in text, text[-2000:]
    bad = [line for line in text.splitlines() if any(w in line.lower() for w in ("warning", "error", "unknown",
                                                                                  "not found", "could not"))]
    assert not bad, bad
    plant = JSBSimPlant(load_aircraft(str(eq28)), "FC1")
    x = plant.reset()
    src = f16_sets["FC1"].fc
    assert np.degrees(x[3]) == pytest.approx(src.alpha0_deg, abs=0.02)
    assert plant.trim["V_fps"] == pytest.approx(src.V_fps, rel=1e-3)


def test_jsbsim_and_surrogate_agree_on_the_generated_aircraft(cli, eq28, tmp_path):
    rc, out, err = cli("compare", "--aircraft", eq28, "--maneuver", "paper-fig1", "--out", tmp_path)
    assert rc == 0, err
    c = json.loads((tmp_path / "compare.json").read_text())
    assert not c["jsbsim"]["diverged"] and not c["surrogate"]["diverged"]
    assert c["states"]["phi_deg"]["max"] < 1.0
    assert c["states"]["alpha_deg"]["max"] < 0.2 and c["states"]["beta_deg"]["max"] < 0.2
    assert c["p_max_deg_s"]["rel_diff"] < 0.05
    for group in ("states", "outputs", "controls", "estimates"):
        for st in c[group].values():
            assert set(st) == {"max", "rms", "t_max_s"} and st["rms"] <= st["max"]
    for png in ("overlay_outputs.png", "difference.png"):
        assert (tmp_path / png).stat().st_size > 10_000
    assert "phi_deg" in out and "p_max" in out


def test_identification_recovers_the_generated_aircrafts_set(eq28):
    truth = params.load(eq28 / "FC1.toml")
    got = identify(JSBSimEvaluator(load_aircraft(str(eq28)), "FC1"), n_samples=2000, seed=1)
    for name in params.W1_NAMES + params.W2_NAMES + params.WU_NAMES:
        assert got.value(name) == pytest.approx(truth.value(name), rel=0.05), name
    # the moments are exactly Eq. 28: those fits are exact
    for eq in ("pdot", "qdot", "rdot"):
        assert got.identification["equations"][eq]["R2"] > 1 - 1e-9
    assert isinstance(got.identification["poorly_excited"], list)


@pytest.mark.parametrize("maneuver,fc", [("f16-fig1", "FC1"), ("f16-fig2", "FC2")])
def test_compare_on_the_f16(cli, tmp_path, maneuver, fc):
    # the paper's law, which tracks both plants tightly enough for their outputs to agree
    rc, out, err = cli("compare", "--adaptation", "lyapunov", "--fc", fc, "--maneuver", maneuver, "--out", tmp_path,
                       "--no-plots")
    assert rc == 0, err
    c = json.loads((tmp_path / "compare.json").read_text())
    # both plants are flown to the same commands: the outputs agree, the unflown states need not
    for name in ("phi_deg", "alpha_deg", "beta_deg"):
        assert c["states"][name]["max"] < 0.05, (name, c["states"][name])
    assert c["p_max_deg_s"]["rel_diff"] < 0.05
    rc, out, err = cli("compare", "--adaptation", "lyapunov", "--fc", fc, "--maneuver", maneuver,
                       "--out", tmp_path / "open", "--open-loop")
    assert rc == 0, err
    o = json.loads((tmp_path / "open" / "compare.json").read_text())
    assert o["mode"] == "open-loop" and o["states"]["phi_deg"]["max"] > c["states"]["phi_deg"]["max"]
    assert (tmp_path / "open" / "open_loop.csv").read_text().count("\n") == 1 + 1601
    assert (tmp_path / "open" / "open_loop.png").is_file()


def test_compare_exits_1_naming_the_plants_that_diverged(cli, tmp_path):
    # a 35 deg sideslip command: past the 30 deg departure guard on any plant that tracks it
    m = tmp_path / "slip.toml"
    m.write_text('name = "too-far"\noutputs = "phi-alpha-beta"\nduration_s = 6.0\n'
                 '[[segment]]\nstart_s = 0.0\ntarget_deg = [0.0, 5.0, 35.0]\n')
    rc, out, err = cli("compare", "--adaptation", "lyapunov", "--fc", "FC1", "--maneuver", m, "--out", tmp_path / "c",
                       "--no-plots")
    c = json.loads((tmp_path / "c" / "compare.json").read_text())
    assert rc == 1 and err.count("\n") == 1 and err.startswith("jsbadapt: ")
    assert c["surrogate"]["diverged"] and "surrogate diverged at t = " in err and "departure: |beta|" in err
    assert "(closed-loop, 1000 Hz, wuh(0) = " in out and ", the paper's adaptation)" in out.splitlines()[0]
    assert out.splitlines()[-1] == f"wrote {tmp_path / 'c'}/compare.json and, beside it, jsbsim/, surrogate/"
    for plant in ("jsbsim", "surrogate"):
        named = f"{plant} diverged at t = {c[plant]['diverged_at_s']:.3f} s" in err if c[plant]["diverged"] \
            else f"{plant} diverged" not in err
        assert named, (plant, err)
