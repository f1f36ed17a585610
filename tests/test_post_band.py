"""Band thickness on synthetic rotation fields of known thickness."""
import numpy as np
import pytest

from srmyade.errors import InputError
from srmyade.post import band_thickness

DIAMETER = 3.0


def _field(thick, *, centre=200.0, n=30000, seed=0, background=0.01, band=0.25):
    rng = np.random.default_rng(seed)
    z = rng.uniform(0.0, 400.0, n)
    rot = rng.normal(0.0, background, n)
    inside = np.abs(z - centre) < 0.5 * thick
    rot[inside] = rng.choice([-1, 1], inside.sum()) * np.abs(rng.normal(band, 0.3 * band, inside.sum()))
    return z, rot, np.full(n, 0.5 * DIAMETER)


@pytest.mark.parametrize("thick", [4.0, 9.8, 13.2, 40.0])
@pytest.mark.parametrize("seed", [0, 1])
def test_known_thickness_within_one_diameter(thick, seed):
    z, rot, r = _field(thick, seed=seed)
    b = band_thickness(z, rot, radius_mm=r, shear_plane_z_mm=200.0)
    assert b["found"]
    assert abs(b["thickness_mm"] - thick) < DIAMETER
    assert abs(b["centre_z_mm"] - 200.0) < 0.5 * DIAMETER
    assert b["bin_mm"] == pytest.approx(DIAMETER)


def test_band_off_the_split_plane_and_without_plane():
    z, rot, r = _field(12.0, centre=215.0, seed=4)
    for plane in (200.0, None):
        b = band_thickness(z, rot, radius_mm=r, shear_plane_z_mm=plane)
        assert abs(b["thickness_mm"] - 12.0) < DIAMETER
        assert abs(b["centre_z_mm"] - 215.0) < DIAMETER


def test_no_band_in_pure_noise():
    rng = np.random.default_rng(5)
    z = rng.uniform(0, 400, 20000)
    b = band_thickness(z, rng.normal(0, 0.01, z.size), radius_mm=np.full(z.size, 1.5),
                       shear_plane_z_mm=200.0)
    assert not b["found"] and b["thickness_mm"] == 0.0 and b["centre_z_mm"] is None


def test_fixed_threshold_and_bin():
    z, rot, _ = _field(20.0, seed=2)
    b = band_thickness(z, rot, shear_plane_z_mm=200.0, threshold_rad=0.1, bin_mm=2.0)
    assert b["threshold_rad"] == 0.1 and b["bin_mm"] == 2.0
    assert abs(b["thickness_mm"] - 20.0) < 2.0
    # the median rule: threshold = 3 x median |rotation|
    b = band_thickness(z, rot, shear_plane_z_mm=200.0, bin_mm=2.0, median_factor=3.0)
    assert b["threshold_rad"] == pytest.approx(3.0 * np.median(np.abs(rot)))


def test_bad_input():
    with pytest.raises(InputError, match="heights but"):
        band_thickness([0.0, 1.0, 2.0], [0.1, 0.2])
    with pytest.raises(InputError, match="at least 3 balls"):
        band_thickness([0.0, 1.0], [0.1, 0.2])
    with pytest.raises(InputError, match="fewer than 3 bins"):
        band_thickness([0.0, 1.0, 2.0], [0.1, 0.2, 0.3], bin_mm=5.0)
    with pytest.raises(InputError, match="median_factor"):
        band_thickness([0.0, 1.0, 2.0], [0.1, 0.2, 0.3], median_factor=0)
