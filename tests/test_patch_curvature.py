"""Relative curvature over a contact patch (rpo.design.curvature) against the DAE's pointwise one."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rpo.design.curvature import PATCH_HALF_WIDTH, _secant_curvature, patch_relative_curvature
from rpo.problem import load_problem
from rpo.problem.run import solve

PROBLEM = Path(__file__).resolve().parents[1] / "problems" / "lma_cn60_worn_tread.yaml"


def test_secant_curvature_is_exact_on_a_parabola_apex():
    # z = -x^2 / (2 R): the secant second difference of a parabola is exact, and z' = 0 at the apex
    R = 300.0
    k = _secant_curvature(lambda x: -(np.asarray(x) ** 2) / (2 * R), np.array([0.0]), 1.7)
    assert k[0] == pytest.approx(-1.0 / R, rel=1e-12)


@pytest.fixture(scope="module")
def tread():
    lp = load_problem(PROBLEM)
    return lp, solve(lp, progress=lambda _: None).design


def test_patch_curvature_tends_to_the_pointwise_one_and_the_shipped_band_is_not_conformal(tread):
    lp, design = tread
    tr = design.trace
    inside = (np.abs(tr.y_w) <= lp.problem.design.y_end) & (np.abs(tr.y_w) > 1e-9)
    for side in tr.designed_sides():
        point = tr.data[f"kappa_rel_{side}"][inside]
        small = patch_relative_curvature(design, side, 0.1)[inside]
        # over ±0.1 mm the secant is the curvature to O(a^2 kappa''): measured median difference 4.7e-6 /mm
        # against a median of 3.6e-3 (0.13 %); a frame or sign error would be of the order of the values
        assert np.median(np.abs(small - point)) < 1e-2 * np.median(np.abs(point))
        patch = patch_relative_curvature(design, side, PATCH_HALF_WIDTH)[inside]
        assert np.min(patch) >= lp.problem.design.min_relative_curvature
