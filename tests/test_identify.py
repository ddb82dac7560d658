"""Identification: exact on the surrogate, faithful on the JSBSim F-16."""

import numpy as np

from jsbadapt import params
from jsbadapt.identification import JSBSimEvaluator, SurrogateEvaluator, identify


def test_surrogate_round_trip_recovers_every_parameter(f16_sets):
    # asymmetric limits, as a model may have them (rad)
    truth = f16_sets["FC2"]
    got = identify(SurrogateEvaluator(truth, [[-0.4, -0.5, -0.4], [0.4, 0.5, 0.3]]), n_samples=400, seed=3)
    for a, b in ((got.w1, truth.w1), (got.w2, truth.w2), (got.wu, truth.wu), (got.plant_only, truth.plant_only)):
        np.testing.assert_allclose(a, b, rtol=1e-6, atol=0)
    for eq in got.identification["equations"].values():
        assert eq["R2"] > 1 - 1e-12


def test_jsbsim_identification_reproduces_the_shipped_set_and_fits_well(f16, f16_sets, tmp_path):
    """A fresh identification at FC1 gives the shipped jsbadapt/data/aircraft/f16/FC1.toml, and the fit is good."""
    shipped = f16_sets["FC1"]
    n = shipped.identification["n_samples"]
    got = identify(JSBSimEvaluator(f16, "FC1"), n_samples=n, seed=shipped.identification["seed"])
    np.testing.assert_allclose(got.w, shipped.w, rtol=1e-9)
    q = got.identification["equations"]
    for eq in ("pdot", "rdot", "alphadot", "betadot"):
        assert q[eq]["R2"] > 0.99, (eq, q[eq])
    assert q["qdot"]["R2"] > 0.98
    # the control derivatives have the signs the aircraft data documents
    assert got.value("l_delta_a") > 0 and got.value("m_delta_e") < 0 and got.value("n_delta_r") < 0
    # inertia ratios from JSBSim's inertia properties
    np.testing.assert_allclose(got.inertia, [0.81, 0.96, 0.67], atol=0.01)
    # the file written is the file read
    params.save(got, tmp_path / "p.toml")
    again = params.load(tmp_path / "p.toml")
    np.testing.assert_array_equal(again.w, got.w)
    assert again.fc == got.fc
