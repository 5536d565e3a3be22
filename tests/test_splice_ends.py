"""The splice beyond the band ends: no step where the rope leaves the band, ramps as steep as the band's curving."""

from __future__ import annotations

import numpy as np
import pytest

from rpo.design.splice import SPLICE_STEP, _build, _longest_ramps
from rpo.profiles.profile import Profile

R = 10.0  # radius of the synthetic traced band [mm]


def _circle(y):
    return -(R - np.sqrt(R**2 - y**2))


@pytest.mark.parametrize("end", [0.013, 0.037, 0.049])  # the band end a fraction of a grid step past a grid point
def test_rope_leaves_the_band_without_a_step(end):
    # a circular band of radius R ending off the splice grid, no wheel anywhere (no ceiling) and a stock far
    # above: beyond each end the rope is the tangent line, so the slope of the spliced curve changes between
    # neighbouring grid cells by at most the band's own turning over one cell, h (1 + z'^2)^1.5 / R <= 1.16 h / R.
    # A rope started at the band end but placed one full step later is offset by the missing fraction of a
    # step times the slope (0.3 here): a slope jump of ~0.1 per cell, 20 times more.
    yy = np.arange(-8.0, 8.0, SPLICE_STEP)
    u = np.linspace(-3.0 - end, 3.0 + end, 121)
    stock = Profile(yy, np.full_like(yy, 5.0), "rail", "flat stock above")
    envelope = np.full(yy.shape, np.inf)
    znew, _ = _build(u, _circle(u), stock, envelope, yy, (2.0, 2.0), 0.02, 0.0)
    slope_jump = np.abs(np.diff(znew, 2)) / SPLICE_STEP
    assert slope_jump.max() < 1.2 * SPLICE_STEP / R
    beyond = yy > u[-1] + SPLICE_STEP
    s_end = u[-1] / np.sqrt(R**2 - u[-1] ** 2)  # |slope| at the band end
    # the straight continuation, within the band's turning over the last partial cell (z'' = (1 + z'^2)^1.5 / R)
    line = np.polyfit(yy[beyond], znew[beyond], 1)
    assert line[0] == pytest.approx(-s_end, abs=SPLICE_STEP * (1 + s_end**2) ** 1.5 / R)


class _Trace:
    """The two columns of a design trace that the ramp bound reads."""

    def __init__(self, kappa_field, kappa_gauge):
        kappa = np.array([kappa_field, 0.5, kappa_gauge])
        self.data = {"y_rail_left": np.array([1.0, 2.0, 3.0]), "kappa_rel_left": kappa}


def test_longest_ramp_keeps_the_relative_curvature_of_the_band_end():
    # the cubic smoothstep ramp of clearance c over L gives the rail a relative curvature c'' = 6 c / L^2 to the
    # extreme wheel at the band end: the longest ramp is the one where that equals the band's kappa_rel there
    clear = 0.02
    longest = _longest_ramps(_Trace(0.018, 0.10), "left", clear, bend=5e-4)
    assert longest["field"] == pytest.approx(np.sqrt(6 * clear / 0.018))
    assert longest["gauge"] == pytest.approx(np.sqrt(6 * clear / 0.10))
    assert 6 * clear / longest["gauge"] ** 2 == pytest.approx(0.10)
    # a conformal band end (kappa_rel <= 0) falls back on the wanted least relative curvature, or no bound
    assert _longest_ramps(_Trace(-1e-3, 0.1), "left", clear, bend=5e-4)["field"] == pytest.approx(np.sqrt(240.0))
    assert _longest_ramps(_Trace(-1e-3, 0.1), "left", clear, bend=0.0)["field"] == np.inf
