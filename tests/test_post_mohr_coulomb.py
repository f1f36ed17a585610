"""Mohr-Coulomb least squares: exact recovery, standard errors, interval coverage, bad input."""
import math

import numpy as np
import pytest
from scipy import stats

from srmyade.errors import InputError
from srmyade.post import fit_mohr_coulomb

SIGMA = np.array([100.0, 200.0, 300.0, 400.0, 500.0])


@pytest.mark.parametrize("c, phi", [(21.4, 29.6), (0.0, 45.0), (55.0, 12.5)])
def test_exact_peaks_recover_c_and_phi(c, phi):
    tau = c + SIGMA * math.tan(math.radians(phi))
    fit = fit_mohr_coulomb(SIGMA, tau)
    assert fit["cohesion_kpa"] == pytest.approx(c, abs=1e-9)
    assert fit["friction_angle_deg"] == pytest.approx(phi, abs=1e-9)
    assert fit["r2"] == pytest.approx(1.0, abs=1e-12)
    assert fit["n_tests"] == 5
    # no scatter: the intervals collapse onto the estimates
    assert fit["cohesion_ci_high_kpa"] - fit["cohesion_ci_low_kpa"] < 1e-6
    assert fit["friction_angle_ci_high_deg"] - fit["friction_angle_ci_low_deg"] < 1e-6


def test_noisy_matches_linregress_and_is_close():
    rng = np.random.default_rng(3)
    sig = np.repeat(SIGMA, 2)
    tau = 30.0 + sig * math.tan(math.radians(35.0)) + rng.normal(0, 4.0, sig.size)
    fit = fit_mohr_coulomb(sig, tau)
    ref = stats.linregress(sig, tau)
    assert fit["tan_phi"] == pytest.approx(ref.slope, rel=1e-12)
    assert fit["cohesion_kpa"] == pytest.approx(ref.intercept, rel=1e-12)
    assert fit["r2"] == pytest.approx(ref.rvalue ** 2, rel=1e-12)
    assert fit["tan_phi_se"] == pytest.approx(ref.stderr, rel=1e-10)
    assert fit["cohesion_se_kpa"] == pytest.approx(ref.intercept_stderr, rel=1e-10)
    assert abs(fit["cohesion_kpa"] - 30.0) < 4 * fit["cohesion_se_kpa"]
    assert fit["friction_angle_deg"] == pytest.approx(35.0, abs=1.0)
    assert fit["cohesion_ci_low_kpa"] < fit["cohesion_kpa"] < fit["cohesion_ci_high_kpa"]
    assert fit["friction_angle_ci_low_deg"] < fit["friction_angle_deg"] < fit["friction_angle_ci_high_deg"]


def test_confidence_intervals_cover_the_truth_95_percent_of_the_time():
    rng = np.random.default_rng(11)
    n_rep, hit_c, hit_phi = 600, 0, 0
    for _ in range(n_rep):
        tau = 20.0 + SIGMA * math.tan(math.radians(30.0)) + rng.normal(0, 6.0, SIGMA.size)
        f = fit_mohr_coulomb(SIGMA, tau)
        hit_c += f["cohesion_ci_low_kpa"] <= 20.0 <= f["cohesion_ci_high_kpa"]
        hit_phi += f["friction_angle_ci_low_deg"] <= 30.0 <= f["friction_angle_ci_high_deg"]
    # binomial(600, 0.95): 3.5 standard deviations is +-0.031
    assert abs(hit_c / n_rep - 0.95) < 0.031
    assert abs(hit_phi / n_rep - 0.95) < 0.031


def test_two_points_fit_without_interval():
    fit = fit_mohr_coulomb([100, 300], [80, 180])
    assert fit["tan_phi"] == pytest.approx(0.5)
    assert fit["cohesion_kpa"] == pytest.approx(30.0)
    assert fit["cohesion_ci_low_kpa"] is None and fit["friction_angle_ci_high_deg"] is None


@pytest.mark.parametrize("sig, tau, words", [
    ([300.0], [200.0], "2 or more different normal stresses"),
    ([300.0, 300.0, 300.0], [200.0, 210.0, 190.0], "2 or more different normal stresses"),
    ([100.0, 200.0], [80.0], "one shear stress per test"),
    ([100.0, 200.0, 300.0], [80.0, float("nan"), 90.0], "finite"),
])
def test_bad_input_is_a_clear_error(sig, tau, words):
    with pytest.raises(InputError, match=words):
        fit_mohr_coulomb(sig, tau)
