"""The NLP's loaded patch width (rpo.optimize.conformity) against the verification's conformal criterion."""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from rpo.contact.kik_piotrowski import kik_piotrowski
from rpo.contact.loaded import CONFORMAL_FACTOR, hertz_reference_width, strip_grid
from rpo.contact.materials import contact_modulus
from rpo.design.splice import _ramp
from rpo.optimize.conformity import patch_width_function, splice_drop, threshold_contact

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"
TREAD = PROBLEMS / "lma_cn60_worn_tread.yaml"
#: the band of the rpo optimize optimum that ended exit 3 on goals.no_conformal_patch (docs/optimization.md §5):
#: its followed contact keeps moving over LMA's 1:40 cone up to |y_w| = 4.8 mm; 74 conformal positions
CONFORMAL_BAND = {"band.rate": 0.74288, "band.rate_end": 0.0389, "band.knee": 1.9961, "band.knee_width": 2.7797}


def _kp_width(kappa: float, force: float, radius: float = 430.0) -> float:
    y = strip_grid(0.01)
    kp = kik_piotrowski(
        y, (0.5 * kappa * y * y)[None], np.full((1, y.size), 1.0 / radius), np.array([force]), contact_modulus()
    )
    return float(kp.width[0])


def test_threshold_is_the_verification_criterion_and_load_free():
    """κ_t makes the KP patch exactly 1.25 × the R300 reference; KP is self-similar, so κ_t is one number."""
    lo, hi = threshold_contact(10000.0, 430.0), threshold_contact(83356.5, 430.0)
    for t in (lo, hi):
        ref = float(hertz_reference_width(t.normal_force, 430.0))
        assert t.width == pytest.approx(CONFORMAL_FACTOR * ref, rel=1e-12)
        # a flatter parabola is conformal, a more curved one is not (strips of 0.01 mm: 1e-3 of the width)
        assert _kp_width(0.97 * t.kappa, t.normal_force) > t.width
        assert _kp_width(1.03 * t.kappa, t.normal_force) < t.width
    # self-similar force law: the same κ_t at 10 and 83.4 kN to the strip width (0.01 mm in 6.4 mm: 0.3 %, and
    # κ ∝ W^-2 doubles that); a relative radius 1/κ_t of ~440 mm against the reference's 300 mm
    assert lo.kappa == pytest.approx(hi.kappa, rel=6e-3)
    assert 1.0 / hi.kappa == pytest.approx(440.0, rel=0.02)
    # scaled(): lengths N^(1/3), penetration N^(2/3)
    w, d0, _ = lo.scaled(hi.normal_force)
    assert w == pytest.approx(hi.width, rel=6e-3) and d0 == pytest.approx(hi.virtual_penetration, rel=6e-3)


@pytest.mark.parametrize("factor", [0.6, 1.0, 1.6])
def test_patch_width_of_a_parabolic_gap(factor):
    """On a parabolic gap ∫(δ - f)_+ = S_t gives δ = δ0_t (κ/κ_t)^(1/3), so W = W_t (κ_t/κ)^(1/3): exact at κ_t,
    and on the same side of W_t as KP's width for any other curvature (the conformal flag is KP's)."""
    t = threshold_contact(83356.5, 430.0)
    kappa = factor * t.kappa
    u = np.arange(-20.0, 20.0001, 0.05)
    gap = 0.5 * kappa * u * u
    length = np.full(u.size, 0.05)
    W = float(patch_width_function(u.size)(gap, length, t.virtual_penetration, t.area))
    # 2 %: the smoothing of max(., 0) (0.1 δ0_t) raises the integral, so δ and W come out ~1 % low (measured)
    assert W == pytest.approx(t.width * factor ** (-1.0 / 3.0), rel=0.02)
    kp = _kp_width(kappa, 83356.5)
    if factor != 1.0:
        assert (W > t.width) == (kp > t.width) == (factor < 1.0)


def test_splice_drop_is_the_concave_hull_of_the_ramp():
    """The rail beyond the band: the ramp up to its inflection, then its tangent (what _rope does on a line)."""
    clear, kappa = 0.02, 5.9e-3
    L = np.sqrt(6 * clear / kappa)
    d = np.linspace(0.0, 3 * L, 301)
    drop = np.array(ca.Function("f", [], [splice_drop(ca.DM(d), kappa, clear)])()["o0"]).ravel()
    ramp = clear * _ramp(d / L)
    # the rope is the highest concave curve under env - ramp: never above that ceiling
    assert np.all(drop >= ramp - 1e-15)
    half = d <= 0.5 * L
    np.testing.assert_allclose(drop[half], ramp[half], atol=1e-15)
    # beyond the inflection a straight line of the ramp's steepest slope 1.5 clear / L (the ceiling is convex there)
    np.testing.assert_allclose(np.diff(drop[~half]) / np.diff(d[~half]), 1.5 * clear / L, rtol=1e-9)
    assert np.all(drop[d >= L] >= clear)


@pytest.mark.slow
def test_nlp_patch_width_agrees_with_the_verification():
    """On the band that rpo optimize chose before (74 conformal positions at 83.4 kN), the NLP's patch ratio at
    each pose is not below the verification's KP patch width / Hertz reference (within the tolerance below)
    and flags the conformal poses; on the problem's own design (none conformal) it stays below 1.25."""
    from rpo.problem.loader import load_problem
    from rpo.problem.optimize import problem_nlp, settings_of
    from rpo.problem.run import solve

    lp = load_problem(TREAD)
    nlp = problem_nlp(lp, settings_of(lp, screening=0, hessian="limited-memory")).nlp
    assert nlp.settings.no_conformal_patch  # from goals.no_conformal_patch
    dv = nlp.variables
    x = nlp.x_start()
    for name, v in CONFORMAL_BAND.items():
        x[dv.index(name)] = v / dv.scale[dv.index(name)]
    for point, conformal in ((nlp.x_start(), False), (x, True)):
        rrd, band = dv.targets(point[: nlp.n_w])
        run = solve(lp, progress=lambda *a: None, chosen=(rrd, band, nlp.roll_fixed))
        assert (len(run.summary["conformal_positions"]) > 0) == conformal
        ratio = np.array(nlp.patch_ratio_f(point))
        i = 0
        for side in ("left", "right"):
            for q in nlp.patch_loads:
                lt = run.loaded[q]
                inside = np.abs(lt.y_w) <= lp.problem.design.y_end + 1e-9
                act = (getattr(lt, f"patch_width_{side}") / getattr(lt, f"hertz_width_{side}"))[inside]
                pred = np.interp(lt.y_w[inside], nlp.patch_poses, ratio[i])
                i += 1
                # tolerance 0.04: KP's 0.05 mm strips are 0.01 of the ratio at 10 kN, the NLP's poses are 0.5 mm
                # apart against the verification's 0.1 mm (a KP jump where a second valley joins the patch sits
                # between poses: worst measured -0.034); the model over-estimates (median +0.03 measured)
                assert np.min(pred - act) > -0.04, (side, q)
                assert np.median(pred - act) > 0.0, (side, q)
                if conformal and q == max(nlp.patch_loads):
                    assert np.all(pred[act > CONFORMAL_FACTOR] > CONFORMAL_FACTOR - 0.04)
        if not conformal:
            assert ratio.max() < CONFORMAL_FACTOR


@pytest.mark.slow
def test_rpo_optimize_tread_has_no_conformal_patch(tmp_path):
    """End to end: with the conformal-patch rows the tread problem's optimum holds under load (exit 0 before: 3)."""
    from rpo.problem.loader import load_problem
    from rpo.problem.optimize import run_optimize

    run, result = run_optimize(load_problem(TREAD), tmp_path / "out", progress=lambda *a: None)
    assert result.success
    assert run.summary["conformal_positions"] == []
    assert all(g["met"] for g in run.summary["goals"].values()), run.summary["goals"]
