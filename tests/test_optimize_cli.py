"""rpo optimize end to end: the run folder holds what rpo design writes plus nlp.json."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from rpo.cli import main

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_optimize_writes_design_outputs_and_nlp_json(tmp_path):
    text = (ROOT / "problems" / "lma_cn60_worn.yaml").read_text().replace("../rpo/data", str(ROOT / "rpo" / "data"))
    text += "optimize:\n  max_iter: 1\n"
    path = tmp_path / "p.yaml"
    path.write_text(text)
    out = tmp_path / "run"
    code = main(["optimize", str(path), "--out", str(out)])
    assert code in (0, 3)  # 3: written, a goal not met (1 iteration is not an optimum)
    nlp = json.loads((out / "nlp.json").read_text())
    assert nlp["iterations"] >= 1 and set(nlp["optimum"]) == set(nlp["start"])
    terms = {"f_rrd", "f_conicity", "f_stress", "f_removal", "f_conformity", "f_population"}
    assert set(nlp["objective_terms"]) == terms
    summary = json.loads((out / "summary.json").read_text())
    design_keys = {"rrd_error_pct", "conicity_3mm", "max_removal_mm", "min_removal_mm", "goals", "design_range_mm"}
    assert design_keys <= set(summary) and "nlp" in summary
    for name in ("rail_left.csv", "rail_right.csv", "contact.csv", "resolved.yaml"):
        assert (out / name).exists()


@pytest.mark.slow
@pytest.mark.parametrize(
    ("problem", "edit"),
    [
        ("lma_cn60_worn.yaml", ("    centre: 8.5\n", "    centre: 4.0\n")),  # failed before the screening (exit 3)
        ("s1002_60e1.yaml", ("", "")),  # as shipped (automatic clearance ramps of the splice)
        # refused before the splice cleared only the design range (+ its reserve): the ±13.5 mm poses' flanges
        # needed the gauge face cut 2.25 mm deeper than the 2 mm widening limit (exit 4)
        ("lma_cn60_worn.yaml", ("  margin: 0.25\n", "  margin: 1.5\n")),
    ],
)
def test_optimize_meets_every_goal_from_a_failing_start(tmp_path, problem, edit):
    text = (ROOT / "problems" / problem).read_text().replace("../rpo/data", str(ROOT / "rpo" / "data"))
    path = tmp_path / "p.yaml"
    path.write_text(text.replace(*edit))
    out = tmp_path / "run"
    code = main(["optimize", str(path), "--out", str(out)])
    nlp = json.loads((out / "nlp.json").read_text())
    assert nlp["status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    assert nlp["screening"]["feasible"] >= 1 and nlp["max_constraint_violation"] <= 1e-4
    summary = json.loads((out / "summary.json").read_text())
    assert [k for k, g in summary["goals"].items() if not g["met"]] == []
    assert code == 0
