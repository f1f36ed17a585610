"""The shear band's own shear rate (issue 18, item 4): srm_contract.shear_rate_profile on
synthetic ball-velocity profiles with a known answer."""
from __future__ import annotations

import math

import numpy as np
import pytest

from srmyade.yade_scripts import srm_contract as contract


def _balls(n, H, rng):
    return rng.uniform(0.0, H, n)


@pytest.mark.parametrize("w_mm", [4.0, 6.0, 10.0])
def test_tanh_band_gives_its_peak_rate(w_mm):
    """v = v0 (1 + tanh((z - zc) / w)) / 2 peaks at v0 / (2 w), at zc."""
    rng = np.random.default_rng(1)
    H, zc, v0, w = 0.4, 0.2, 1e-3, w_mm * 1e-3
    z = _balls(200_000, H, rng)
    vx = v0 * 0.5 * (1 + np.tanh((z - zc) / w))
    slab = 2e-3
    g, z_at = contract.shear_rate_profile(z, vx, 0.0, H, bin_width=slab)
    # zc on a slab edge: the two slab means differ by v0 (w/b) ln cosh(b/w), their balls' mean
    # heights by b, so the quotient is v0 w ln cosh(b/w) / b^2 (-> v0 / 2w as b/w -> 0)
    assert g == pytest.approx(v0 * w * math.log(math.cosh(slab / w)) / slab ** 2, rel=0.01)
    assert g == pytest.approx(v0 / (2 * w), rel=0.05)
    assert z_at == pytest.approx(zc, abs=2e-3)
    # the nominal rate v0 / H that the DST's inertial number uses is far below it
    assert g / (v0 / H) == pytest.approx(H / (2 * w), rel=0.05)


def test_velocity_noise_averages_out_in_the_slabs():
    """Ball velocity fluctuations 10x the band's mean step do not swamp the band's rate when
    each slab holds enough balls (the slab mean's noise falls as 1/sqrt(n))."""
    rng = np.random.default_rng(2)
    H, zc, v0, w = 0.08, 0.04, 1e-2, 5e-3
    z = _balls(50_000, H, rng)
    vx = v0 * 0.5 * (1 + np.tanh((z - zc) / w)) + rng.normal(0.0, 0.2 * v0, z.size)
    g, _ = contract.shear_rate_profile(z, vx, 0.0, H, bin_width=4e-3)
    exact = v0 / (2 * w)
    # 4 mm slabs, 0.8 w: the quotient of the slab means is 0.91 of the peak (zc on an edge)
    slab = 4e-3
    smeared = v0 * w * math.log(math.cosh(slab / w)) / slab ** 2
    assert smeared == pytest.approx(0.909 * exact, rel=0.01)
    assert g == pytest.approx(smeared, rel=0.1)


def test_rigid_motion_and_empty_profiles():
    rng = np.random.default_rng(3)
    z = _balls(1000, 0.1, rng)
    g, _ = contract.shear_rate_profile(z, np.full(z.size, 0.3), 0.0, 0.1, bin_width=0.01)
    assert g == pytest.approx(0.0, abs=1e-12)  # a rigid translation has no shear
    g, z_at = contract.shear_rate_profile(z[:2], np.zeros(2), 0.0, 0.1, bin_width=0.01)
    assert g == 0.0 and math.isnan(z_at)  # fewer than two slabs with 3 balls


def test_linear_profile_is_exact():
    rng = np.random.default_rng(4)
    z = _balls(10_000, 0.2, rng)
    g, _ = contract.shear_rate_profile(z, 0.05 * z, 0.0, 0.2, bin_width=0.01)
    assert g == pytest.approx(0.05, rel=1e-9)
