"""The opening of a rail head by a disk (rpo.design.rounding) on shapes with a known answer."""

from __future__ import annotations

import numpy as np
import pytest

from rpo.design.rounding import CENTRE_STEP, open_head

H = 0.05  # the splice grid step [mm]
R = 4.0  # disk radius [mm]
#: smooth parts: the disks on the centre grid CENTRE_STEP * H apart, within (step / 2)^2 / (2 R) of the exact ones
ARC_TOLERANCE = (0.5 * CENTRE_STEP * H) ** 2 / (2 * R)


def _chord_sag(a: float) -> float:
    """How far a disk resting on samples of a line of slope ``a`` may cross it between them [mm]."""
    return (0.5 * H * np.sqrt(1 + a * a)) ** 2 / (2 * R)


@pytest.mark.parametrize("a", [0.1, 0.6, 2.0])  # a 12°, 62° and 127° corner: tread, gauge corner, gauge face
def test_a_v_corner_becomes_an_arc_of_the_radius_tangent_to_both_sides(a):
    y = np.arange(-6.0, 6.0 + H / 2, H) + 0.013  # the corner between two samples
    z = -a * np.abs(y)
    out = open_head(y, z, -a * np.sign(y), R)
    # the disk touching both lines: centre (0, -R sqrt(1 + a^2)), tangent at |y| = R a / sqrt(1 + a^2)
    yt = R * a / np.sqrt(1 + a * a)
    arc = -R * np.sqrt(1 + a * a) + np.sqrt(np.maximum(R * R - y * y, 0.0))
    expected = np.where(np.abs(y) < yt, arc, z)
    # the disks rest on the samples: the arc may stand above the exact one by what a disk crosses a line
    # between two samples (3.9e-4 mm at slope 2, 1e-6 mm at 0.1); never below it by more than rounding
    assert np.max(out - expected) < _chord_sag(a)
    assert np.min(out - expected) > -1e-9
    # the lines beyond the tangent points are returned exactly (up to the float rounding of (z - q) + q)
    far = np.abs(y) > yt + H
    np.testing.assert_allclose(out[far], z[far], rtol=0.0, atol=1e-13)


def test_arcs_at_least_as_wide_as_the_disk_straight_and_concave_parts_are_unchanged():
    y = np.arange(-3.0, 3.0 + H / 2, H)
    for z, s in (
        (np.sqrt((1.5 * R) ** 2 - y**2), -y / np.sqrt((1.5 * R) ** 2 - y**2)),  # convex arc R' = 1.5 R
        (0.3 * y, np.full_like(y, 0.3)),  # straight
        (0.02 * y**2, 0.04 * y),  # concave hollow
    ):
        out = open_head(y, z, s, R)
        # exact, not within a tolerance: the disk tangent at each sample fits, and gives the sample back
        assert np.max(np.abs(out - z)) <= 1e-12


def test_the_rounding_never_adds_metal_and_is_idempotent():
    # a worn-looking head: crown, a sharp ridge, a lip and a step, with 5 µm noise
    rng = np.random.default_rng(3)
    y = np.arange(-20.0, 20.0, H)
    z = -(y**2) / 600 - 0.8 * np.abs(y - 8.0).clip(max=1.0) + 0.3 * (y < -12) + 5e-3 * rng.standard_normal(y.size)
    s = np.gradient(z, y)
    once = open_head(y, z, s, R)
    assert np.all(once <= z)
    assert np.max(z - once) > 0.1  # it did round something (the ridge, the step)
    twice = open_head(y, once, np.gradient(once, y), R)
    assert np.all(twice <= once)
    # opening is idempotent; the sampled one within the arc tolerance (the second pass sees sampled arcs)
    assert np.max(once - twice) < 10 * ARC_TOLERANCE


def test_no_convex_part_sharper_than_the_disk_remains():
    y = np.arange(-6.0, 6.0 + H / 2, H)
    z = -(np.abs(y) ** 1.5) * 0.5 - 0.4 * np.abs(y - 2.0)  # a cusp-like crown and a corner
    out = open_head(y, z, np.gradient(z, y), R)
    theta = np.arctan(np.diff(out) / H)
    kappa = np.diff(theta) / (H * np.sqrt(1 + (np.diff(out)[1:] / H) ** 2))  # turning per arc length [1/mm]
    # convex turning at most 1/R, plus the arc tolerance's second difference (ARC_TOLERANCE / H^2 ~ 2e-3 /mm)
    assert kappa.min() > -(1.0 / R) * 1.02


def test_bad_radius_is_refused():
    y = np.arange(0.0, 1.0, H)
    with pytest.raises(ValueError, match="radius"):
        open_head(y, y, np.ones_like(y), 0.0)


def test_a_near_vertical_sample_stays_finite_and_bad_input_is_refused():
    # a slope of 1e9 puts the tangent disk's centre a radius away to within rounding: the blocked sample must
    # still be reached by its own disk (no -inf), and NaN heights are refused rather than spread
    y = np.arange(-2.0, 2.0 + H / 2, H)
    z = -0.5 * np.abs(y)
    s = -0.5 * np.sign(y)
    s[y.size // 2] = 1e9
    out = open_head(y, z, s, R)
    assert np.all(np.isfinite(out)) and np.all(out <= z)
    with pytest.raises(ValueError, match="finite"):
        open_head(y, np.where(y > 1.0, np.nan, z), s, R)
