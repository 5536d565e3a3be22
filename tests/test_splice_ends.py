"""The splice beyond the band ends: no step where the rope leaves the band, ramps as steep as the band's curving,
no corner where the wheels touch."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rpo.contact.sweep import contact_sweep
from rpo.design.splice import SPLICE_STEP, _build, _longest_ramps, rounding_radius
from rpo.problem import load_problem
from rpo.problem.run import solve
from rpo.profiles.profile import Profile
from rpo.stress import stress_sweep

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


# -- the shipped flagship: no corner where its wheels touch, a grid-converged flange-root pressure -------------

FLAGSHIP = Path(__file__).resolve().parents[1] / "problems" / "lma_cn60_worn.yaml"
#: BEM p_max of the worn CN60 rails at 83.4 kN, grid-converged (tests/test_peak_pressure.py: 6638 / 6627 MPa)
WORN_P_MAX = 6638.0


@pytest.fixture(scope="module")
def flagship():
    lp = load_problem(FLAGSHIP)
    return lp, solve(lp, progress=lambda _: None)


def test_flagship_rails_have_no_corner_sharper_than_the_rounding_radius(flagship):
    lp, run = flagship
    t = run.verification.table
    inside = np.abs(t.y_w) <= lp.problem.design.y_end + 1e-9
    for side, sr in run.design.rails.items():
        radius = rounding_radius(run.design.trace, side)
        # 0.8 x the traced gauge corner (R5.8 at the end of the traced range): a corner of a few mm, not an edge
        assert 4.0 < radius < 5.0
        # where the wheels of the design range touch, under the service load: every contact point +- half the
        # widest loaded patch (10.5 mm at 83.4 kN); the spline of the written rail, 0.01 mm apart
        half = 0.5 * max(np.nanmax(getattr(lt, f"patch_width_{side}")[inside]) for lt in run.loaded.values())
        yr = getattr(t, f"y_rail_{side}")[inside]
        y = np.arange(yr.min() - half, yr.max() + half, 0.01)
        assert np.max(np.abs(sr.profile.curvature(y))) <= 1.0 / radius
        # anywhere on the rail: the samples' turning per chord length stays within the rounding's own convex bound
        # (the corners where the ground head meets the stock were R1-R2.5 before the rounding); on an arc of R the
        # chords overstate the curvature by (Δ/2) / sin(Δ/2) - 1 < 1e-3 at these spacings: 1 %
        p = sr.profile
        theta = np.arctan2(np.diff(p.z), np.diff(p.y))
        ds = np.hypot(np.diff(p.y), np.diff(p.z))
        assert np.min(np.diff(theta) / (0.5 * (ds[1:] + ds[:-1]))) > -1.01 / radius


def test_flagship_flange_root_pressure_is_grid_converged_and_below_the_worn_rail(flagship):
    # the largest BEM p_max over the design range is at |y_w| = 11.9 mm on the flange root (measured 4485 MPa
    # at 0.2 mm cells over y_w = -12 ... 12, 4483 at 0.1, 4485 at 0.05 mm); before the splice fix an 8 µm step
    # at the end of the traced gauge corner gave 4956 / 6024 / 8153 MPa at 0.2 / 0.1 / 0.05 mm for y_w = -12
    lp, run = flagship
    table = contact_sweep(run.design.new_pair(), np.array([-12.0, -11.9]))
    p = {}
    for grid in (0.2, 0.1):
        df = stress_sweep(table, load=lp.problem.verify.load, models=("kp", "bem"), grid=grid).to_dataframe()
        p[grid] = df[(df.side == "right") & (df.contact == 0)].p_max_bem.to_numpy(float)
    # converged: the halved cells move it by < 2 % (measured 0.2 %); the goal: >= 10 % below the worn rail
    np.testing.assert_allclose(p[0.1], p[0.2], rtol=0.02)
    assert np.max(p[0.1]) < 0.9 * WORN_P_MAX
