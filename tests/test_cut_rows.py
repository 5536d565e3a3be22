"""The NLP's cut-depth rows: the splice's cut beyond the band, seen before the splice is made.

Beyond the band the splice follows the lowest wheel surface of the cleared poses lowered by the clearance; on the
flagship that is the gauge-face cut, 2.78 / 2.81 mm deep (normal) at y = 33 mm at the start design. The rows
(``rpo.optimize.grinding_rows.cut_rows``, one KS block per rail and end) ask every cleared wheel, lowered by the
clearance, to stay above the stock moved ``max_removal - CUT_MARGIN`` inward along its normal, so that ``max_removal -
CUT_MARGIN - 0.01 mm x row`` reads the cut depth the splice will make there.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from rpo.cli import main
from rpo.design.pipeline import design_rails
from rpo.errors import SolveError
from rpo.optimize.grinding_rows import CUT_MARGIN
from rpo.optimize.objectives import TERMS
from rpo.problem import load_problem
from rpo.problem.optimize import accept, problem_nlp, settings_of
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
    p = np.concatenate([nlp.weights_vector(nlp.settings.weights), np.full(len(TERMS), 1e6)])
    g = np.array(nlp.g_f(nlp.x_start(), p)).ravel()
    at = [i for i, b in enumerate(nlp.row_blocks) if b == "cut_depth"]
    rows, lower = g[at], nlp.lbg[at]
    assert rows.size == 4  # per rail: the gauge face (flange-side poses), the field side (the others)
    for (gauge, field), side in zip(rows.reshape(2, 2), ("left", "right"), strict=True):
        rail = design.rails[side]
        beyond = rail.y > rail.design_region[1]
        cut = float(np.max(rail.removal[beyond]))  # the splice's gauge-face cut, normal depth [mm]
        read = LIMIT - CUT_MARGIN - 0.01 * gauge
        # necessary: never deeper than the splice's cut, but for the KS aggregate's bias (<= log(n)/ρ rows,
        # 1 µm); tight: the rows' stock points are 0.25 mm apart, the cut's deepest point between two of them
        # (measured 2.6 and 2.1 µm shallower; on a 0.02 mm grid the same rows read 0.4 µm under the splice)
        assert cut - 0.005 <= read <= cut + 0.001
        # the field side is cut by the concave rope under the wheels (an inherited hollow ground out: 0.43 mm
        # there), not by a wheel dipping in: the rows are a bound, far from binding (they read < 0.35 mm)
        field_cut = float(np.max(rail.removal[rail.y < rail.design_region[0]]))
        assert LIMIT - CUT_MARGIN - 0.01 * field < field_cut
    # the right rail's cut (2.81 mm) breaks the limit and its row says so; the left's (2.78 mm) does not
    assert rows[2] < lower[2] and rows[0] > lower[0]


def _problem(tmp_path: Path, limit: float) -> Path:
    text = (ROOT / "problems" / "lma_cn60_worn.yaml").read_text().replace("../rpo/data", str(ROOT / "rpo" / "data"))
    path = tmp_path / f"p{limit}.yaml"
    path.write_text(text.replace("max_removal: 3.0", f"max_removal: {limit}"))
    return path


@pytest.mark.slow
def test_a_removal_limit_below_the_unconstrained_cut_is_met(tmp_path):
    # without the rows the NLP reached the same optimum whatever max_removal (its rows on the traced points
    # bind at 0.7 mm): a gauge-face cut of 2.827 mm, exit 3 on grinding.max_removal at 2.82 (measured, main
    # f0c783c). The rows steer to a design of the same basin that cuts less (measured 2.817 mm, every goal met)
    out = tmp_path / "run"
    code = main(["optimize", str(_problem(tmp_path, 2.82)), "--out", str(out)])
    summary = json.loads((out / "summary.json").read_text())
    assert summary["max_removal_mm"] <= 2.82
    assert [k for k, g in summary["goals"].items() if not g["met"]] == []
    assert code == 0


@pytest.mark.slow
def test_an_unreachable_removal_limit_is_refused_naming_the_rows(tmp_path):
    # 2.5 mm: no design of the ±12 mm range keeps the flange clear with so shallow a gauge-face cut. The start
    # breaks the rows by its own cut less the limit (2.81 - 2.5 mm: measured 31.0 rows of 0.01 mm), the least
    # violating of the 128 screened candidates by 28.2: > 25 (0.25 mm) says the rows see the whole excess.
    # Ipopt is stopped early (3 iterations; the full run refuses after 3 x 60, exit 4, cut_depth first): the
    # refusal lists the block among the three worst
    lp = load_problem(_problem(tmp_path, 2.5))
    pn = problem_nlp(lp, settings_of(lp, max_iter=3))
    result = pn.nlp.solve(trust_region=False)
    assert result.screening["feasible"] == 0 and result.screening["violation"] > 25.0
    assert "cut_depth" in list(result.stats["violated_blocks"])[:3]
    with pytest.raises(SolveError, match="cut_depth"):
        accept(result)
