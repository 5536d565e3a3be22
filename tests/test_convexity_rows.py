"""The NLP's convex-head rows bound the traced rail's curvature, wherever the contact moves slowly."""

from __future__ import annotations

import numpy as np
import pytest

from rpo.design.splice import CONCAVE_TOLERANCE
from rpo.optimize.nlp import KS_RHO, convexity_rows


def _rows(curvature: float, du: float, side: str) -> float:
    """Row of a traced rail of constant curvature [1/mm, > 0 concave in the rail frame] whose contact moves at
    ``du`` [mm per mm of y_w] (left: to larger y; right: mirrored, so du and the tangent turn change sign)."""
    sgn = 1.0 if side == "left" else -1.0
    # dθ/dy_w = κ ds/dy_w, with ds = du on a flat-ish head (slope << 1)
    return float(convexity_rows(np.array(curvature * sgn * du), np.array(sgn * du), side))


@pytest.mark.parametrize("side", ["left", "right"])
@pytest.mark.parametrize("du", [0.9, 0.06, 0.03])
def test_convex_crown_passes_and_concave_head_fails_at_any_contact_speed(side, du):
    n = 240  # rows of a ±12 mm design range at 0.1 mm
    bias = np.log(n) / KS_RHO  # the KS block accepts rows down to -bias
    # a new R300 crown (convex: curvature -1/300) passes with margin, at the fast and at the nearly stopped contact
    assert _rows(-1.0 / 300.0, du, side) > bias
    # the traced rail exactly at the concave tolerance sits on the bound
    assert _rows(CONCAVE_TOLERANCE, du, side) == pytest.approx(0.0, abs=1e-12)
    # a 500 mm concave radius (the spliced head of the former bound's S1002/CN60 optimum, docs §4) is refused
    # beyond the KS bias even at 0.03 mm/mm, where the former bound -1e-3 rad/mm allowed down to R30
    assert _rows(1.0 / 500.0, du, side) < -bias
