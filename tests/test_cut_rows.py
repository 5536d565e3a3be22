"""The NLP's cut-depth rows: the splice's cut beyond the band, seen before the splice is made.

Beyond the band the splice follows the lowest wheel surface of the cleared poses lowered by the clearance; on the
flagship that is the gauge-face cut, 2.78 / 2.81 mm deep (normal) at y = 33 mm at the start design. The rows
(``DesignNLP._cut_rows``, one KS block per rail and end) ask every cleared wheel, lowered by the clearance, to
stay above the stock moved ``max_removal`` inward along its normal, so that ``max_removal - 0.01 mm x row`` reads
the cut depth the splice will make there.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rpo.design.pipeline import design_rails
from rpo.problem import load_problem
from rpo.problem.optimize import problem_nlp
from rpo.problem.run import targets

ROOT = Path(__file__).resolve().parents[1]
#: just below the flagship start's right-rail gauge-face cut (2.813 mm), above its left (2.783 mm): the
#: right gauge row is violated, the left one met, and both read the depth near the threshold (where the
#: first-order reading ``M - row`` is exact)
LIMIT = 2.8


@pytest.fixture(scope="module")
def flagship(tmp_path_factory):
    """The flagship with ``grinding.max_removal: 2.8``: its NLP and the start design spliced as rpo design does."""
    text = (ROOT / "problems" / "lma_cn60_worn.yaml").read_text().replace("../rpo/data", str(ROOT / "rpo" / "data"))
    path = tmp_path_factory.mktemp("cut") / "p.yaml"
    path.write_text(text.replace("max_removal: 3.0", f"max_removal: {LIMIT}"))
    lp = load_problem(path)
    pr = lp.problem
    pn = problem_nlp(lp)
    nlp = pn.nlp
    rrd, band = targets(pr, pn.original)
    reach = pr.design.y_end + pr.design.margin
    design = design_rails(
        lp.pair(),
        rrd,
        band,
        y_range=(-reach, reach),
        wheel_range=nlp.wheel_range,
        evaluated=(-pr.design.y_end, pr.design.y_end),
        gap_tolerance=pr.design.gap_tolerance,
        max_removal=pr.grinding.max_removal,
        min_relative_curvature=pr.design.min_relative_curvature,
    )
    return nlp, design


def test_cut_rows_read_the_splice_cut_depth(flagship):
    nlp, design = flagship
    p = np.concatenate([nlp.weights_vector(nlp.settings.weights), np.full(5, 1e6)])
    g = np.array(nlp.g_f(nlp.x_start(), p)).ravel()
    at = [i for i, b in enumerate(nlp.row_blocks) if b == "cut_depth"]
    rows, lower = g[at], nlp.lbg[at]
    assert rows.size == 4  # per rail: the gauge face (flange-side poses), the field side (the others)
    for (gauge, field), side in zip(rows.reshape(2, 2), ("left", "right"), strict=True):
        rail = design.rails[side]
        beyond = rail.y > rail.design_region[1]
        cut = float(np.max(rail.removal[beyond]))  # the splice's gauge-face cut, normal depth [mm]
        read = LIMIT - 0.01 * gauge
        # necessary and tight: the rows read the cut within 0.01 mm (measured: 4 and 5 µm deeper than the splice
        # of rpo design's own trace -- the NLP's grid trace, its KS least-removal shift (<= 7 µm higher than the
        # splice's, which also lowers by BLEND), the KS aggregate (<= 1 µm) and the first-order normal distance)
        assert read == pytest.approx(cut, abs=0.01)
        # the field side is cut by the concave rope under the wheels (an inherited hollow ground out: 0.43 mm
        # there), not by a wheel dipping in: the rows are a bound, far from binding (they read < 0.35 mm)
        field_cut = float(np.max(rail.removal[rail.y < rail.design_region[0]]))
        assert LIMIT - 0.01 * field < field_cut
    # the right rail's cut (2.81 mm) breaks the limit and its row says so; the left's (2.78 mm) does not
    assert rows[2] < lower[2] and rows[0] > lower[0]
