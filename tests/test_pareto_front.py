"""The verified front of rpo pareto from its table: repeats merged, constant objectives, nondominated as
recomputed from the pareto.csv columns alone, the normalised hypervolume."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from rpo.problem import load_problem
from rpo.problem.front import FRONT, summarise
from rpo.problem.peak_pressure import PeakPressure

ROOT = Path(__file__).resolve().parents[1]


def _rows(n: int, seed: int = 2) -> list[tuple[dict, None]]:
    rng = np.random.default_rng(seed)
    rows = []
    for k in range(n):
        y_end = [12.0, 10.0, 8.0][k % 3]
        rows.append(
            {
                "id": f"y{y_end:g}w{k:02d}",
                "kind": "weighted",
                "design_range_mm": y_end,
                "f_rrd": 0.1,
                "f_conicity": 3.3e-7,
                "f_stress": 0.7,
                "f_removal": 0.4,
                "verified_rrd_error_pct": rng.uniform(0.6, 0.95),
                "verified_rrd_error_design_pct": 0.0,
                "verified_rrd_error_loaded_pct": rng.uniform(2.0, 4.0),
                "verified_conicity_3mm": 0.065 + rng.uniform(-0.01, 0.01),
                "verified_p_max_mpa": rng.uniform(4400, 4700),
                "removal_area_mm2": rng.uniform(0.5, 7.0),
                "max_removal_mm": rng.uniform(0.3, 2.9),
                "min_removal_mm": 0.0,
                "goals_met": True,
                "p_max_goal_met": True,
                "status": "Solve_Succeeded",
                "x.conicity": rng.uniform(0.05, 0.08),
            }
        )
        rows[-1]["conicity_distance"] = abs(rows[-1]["verified_conicity_3mm"] - 0.065)
    return [(r, None) for r in rows]


def _summarise(results):
    lp = load_problem(ROOT / "problems" / "lma_cn60_worn.yaml")
    worn = PeakPressure(6000.0, 6638.0, ("left", 9.0), 6, 6627.0)
    times = {"wall": 1.0, "own_design": 0.1, "weighted_chains": 0.5, "after_weighted_chains": 0.4}
    return summarise(lp, results, None, None, worn, times, 2, None)


def _recomputed_nondominated(t: pd.DataFrame, max_removal: float) -> np.ndarray:
    """From the csv columns only: verified, not merged, removal-only, within the removal limit; then brute force."""
    F = np.column_stack([sense * t[c].to_numpy(float) for c, sense, _ in FRONT])
    ok = np.all(np.isfinite(F), axis=1) & (t.merged_into.fillna("") == "").to_numpy()
    ok &= (t.min_removal_mm.to_numpy(float) >= -0.01) & (t.max_removal_mm.to_numpy(float) <= max_removal)
    nd = np.zeros(len(t), bool)
    for i in np.flatnonzero(ok):
        nd[i] = not any(np.all(F[j] <= F[i]) and np.any(F[j] < F[i]) for j in np.flatnonzero(ok) if j != i)
    return nd


def test_nondominated_recomputes_from_the_verified_columns_and_repeats_merge():
    results = _rows(12)
    # a design reached twice (two warm starts): every verified figure and variable equal
    twin = dict(results[4][0], id="y10eremo00", kind="epsilon")
    results.append((twin, None))
    # a failed point: no verified figures
    results.append(({"id": "y8w99", "kind": "weighted", "design_range_mm": 8.0, "status": "failed: IDAS"}, None))
    run = _summarise(results)
    t = run.table
    assert t.set_index("id").merged_into["y10eremo00"] == results[4][0]["id"]
    assert (t.merged_into != "").sum() == 1 and run.summary["merged"] == 1
    assert not t.set_index("id").nondominated["y10eremo00"]
    # pareto.csv's own flag equals the front recomputed from its verified columns
    t2 = pd.read_csv(pd.io.common.StringIO(t.to_csv(index=False)), keep_default_na=False, na_values=[""])
    t2["merged_into"] = t2.merged_into.astype(str).replace("nan", "")
    assert np.array_equal(_recomputed_nondominated(t2, 3.0), t.nondominated.to_numpy(bool))
    s = run.summary
    assert 0 < s["hypervolume_normalised"] < 1
    assert s["constant_objectives"] == []


def test_a_constant_objective_is_reported_and_spans_no_volume():
    results = _rows(9)
    for r, _ in results:
        r["conicity_distance"] = 3.3e-7  # the window term of before: met everywhere
    run = _summarise(results)
    assert run.summary["constant_objectives"] == ["conicity_distance"]
    hv = run.summary["hypervolume_normalised"]
    # dropping the constant column by hand gives the same volume (it is not part of the normalised box)
    from rpo.optimize.pareto_set import normalised_hypervolume

    nd = run.front.nondominated()
    F = np.delete(run.front.F[nd], 1, axis=1)
    assert hv == pytest.approx(normalised_hypervolume(F, F.min(axis=0), F.max(axis=0)), rel=1e-9)


def test_the_front_figures_are_written_without_the_constant_objective(tmp_path):
    from dataclasses import replace

    from rpo.problem.front import write_pareto

    results = _rows(9)
    for r, _ in results:
        r["conicity_distance"] = 3.3e-7
    run = replace(_summarise(results), knee=None)  # the knee's full report is rpo design's, tested there
    lp = load_problem(ROOT / "problems" / "lma_cn60_worn.yaml")
    write_pareto(run, lp, tmp_path, progress=lambda *_: None)
    for name in ("pareto.csv", "pareto_front.png", "pareto_parallel.png", "summary.json", "resolved.yaml"):
        assert (tmp_path / name).stat().st_size > 0
    t = pd.read_csv(tmp_path / "pareto.csv")
    assert {"merged_into", "design_range_mm", "max_removal_mm", "verified_rrd_error_pct"} <= set(t.columns)
    assert {"verified_p_max_mpa", "nondominated", "removal_area_mm2"} <= set(t.columns)


class _Report:
    """A stand-in for the knee's BEM design report: every goal met except those listed per point id."""

    def __init__(self, unmet: dict[str, list[str]], loaded: dict[str, float] | None = None):
        self.unmet, self.loaded, self.calls = unmet, loaded or {}, []

    def __call__(self, lp, pid, y_end, factor, chosen, out):
        self.calls.append(pid)
        if out is not None:
            out.mkdir(parents=True)
            (out / "summary.json").write_text(pid)
        goals = {g: {"met": g not in self.unmet.get(pid, [])} for g in ("rrd_error_pct", "no_conformal_patch")}
        return {"goals": goals, "loaded_bem": {"rrd_error_pct_loaded": {"83356.5": self.loaded.get(pid, 2.0)}}}


def test_a_knee_the_bem_rejects_is_replaced_by_the_next_and_its_row_recounted():
    from rpo.problem.front import confirm_knee

    run = _summarise(_rows(9))
    first = run.knee
    assert run.summary["knee_among"] == "usable"
    lp = load_problem(ROOT / "problems" / "lma_cn60_worn.yaml")
    report = _Report({first: ["no_conformal_patch"]})
    out = confirm_knee(run, lp, progress=lambda *_: None, report=report)
    # the second knee is the knee of the usable designs without the first (the front's own knee order)
    mask = run.table.usable.to_numpy(bool) & (run.table.id != first).to_numpy()
    second = run.front.ids[run.front.knee(mask)[0]]
    assert report.calls == [first, second] and out.knee == second
    row = out.table.set_index("id").loc[first]
    assert not row.goals_met and not row.usable and row.goals_unmet == "no_conformal_patch(BEM)"
    s = out.summary
    assert s["knee_bem"] == {
        "checked": [first, second],
        "confirmed": second,
        "rejected": {first: ["no_conformal_patch"]},
        "unmet": {},
        "y_w_step_mm": 1.0,
        "rrd_error_loaded_bound_pct": None,
    }
    assert s["goals_met"] == run.summary["goals_met"] - 1 and s["usable"] == run.summary["usable"] - 1
    assert s["knee_row"]["id"] == second and out.knee_report is None  # no folder given: nothing written
    # confirmed once: a second call does not check again
    assert confirm_knee(out, lp, progress=lambda *_: None, report=report) is out and len(report.calls) == 2


def test_a_knee_above_the_loaded_bound_is_passed_over_but_keeps_its_goals():
    from dataclasses import replace

    from rpo.problem.front import KNEE_BOUND, confirm_knee

    run = _summarise(_rows(9))
    first = run.knee
    lp = load_problem(ROOT / "problems" / "lma_cn60_worn.yaml")
    pareto = lp.problem.optimize.pareto.model_copy(update={"knee_rrd_error_loaded_pct": 2.0})
    optimize = lp.problem.optimize.model_copy(update={"pareto": pareto})
    lp = replace(lp, problem=lp.problem.model_copy(update={"optimize": optimize}))
    # the first candidate meets every goal but holds its RRD at the service load to 2.08 %: above the bound
    report = _Report({}, loaded={first: 2.08, **{pid: 1.96 for pid in run.table.id if pid != first}})
    out = confirm_knee(run, lp, progress=lambda *_: None, report=report)
    mask = run.table.usable.to_numpy(bool) & (run.table.id != first).to_numpy()
    second = run.front.ids[run.front.knee(mask)[0]]
    assert report.calls == [first, second] and out.knee == second
    s = out.summary
    assert s["knee_bem"]["rejected"] == {first: [KNEE_BOUND]} and s["knee_bem"]["confirmed"] == second
    assert s["knee_bem"]["rrd_error_loaded_bound_pct"] == 2.0
    # passed over, not failed: its row still meets every goal, and the counts stay
    row = out.table.set_index("id").loc[first]
    assert row.goals_met and row.usable and row.rrd_error_loaded_bem_pct == 2.08
    assert s["goals_met"] == run.summary["goals_met"] and s["usable"] == run.summary["usable"]
    assert out.table.set_index("id").loc[second].rrd_error_loaded_bem_pct == 1.96
    # the points no candidate check reached have no BEM figure
    assert out.table.rrd_error_loaded_bem_pct.isna().sum() == len(out.table) - 2


def test_candidates_checked_in_batches_give_the_serial_outcome(tmp_path):
    from rpo.problem.front import confirm_knee

    run = _summarise(_rows(9))
    lp = load_problem(ROOT / "problems" / "lma_cn60_worn.yaml")
    serial = _Report({run.knee: ["no_conformal_patch"]}, loaded={})
    one = confirm_knee(run, lp, progress=lambda *_: None, report=serial)
    second = one.knee
    # three at a time: the first fails, the second passes, the third was computed but is not read
    batched = _Report({run.knee: ["no_conformal_patch"]}, loaded={})
    three = confirm_knee(run, lp, progress=lambda *_: None, report=batched, workers=3, folder=tmp_path)
    assert batched.calls[:2] == serial.calls == [run.knee, second] and len(batched.calls) == 3
    assert three.knee == second and three.summary["knee_bem"] == one.summary["knee_bem"]
    assert three.table.rrd_error_loaded_bem_pct.notna().sum() == 2
    pd.testing.assert_frame_equal(three.table, one.table)
    # the knee's report is the one kept, the other candidates' are removed
    assert three.knee_report == tmp_path / "knee" and (tmp_path / "knee" / "summary.json").read_text() == second
    assert sorted(p.name for p in tmp_path.iterdir()) == ["knee"]


#: which points the stand-in report of the worker processes fails (set before the pool forks: the workers read it)
_FAILING: dict[str, list[str]] = {}


def _worker_report(lp, pid, y_end, factor, chosen, out):
    """A module-level stand-in of the knee's BEM report (it runs in a worker process): writes its folder."""
    if _FAILING.get(pid) == ["raise"]:
        raise RuntimeError(f"report of {pid} failed")
    out.mkdir(parents=True)
    (out / "summary.json").write_text(pid)
    goals = {"no_conformal_patch": {"met": "no_conformal_patch" not in _FAILING.get(pid, [])}}
    return {"goals": goals, "loaded_bem": {"rrd_error_pct_loaded": {"83356.5": 1.5}}}


def test_candidates_on_worker_processes_spend_the_budget_in_batches(tmp_path, monkeypatch):
    from rpo.problem import front

    monkeypatch.setattr(front, "_bem_report", _worker_report)  # the default report: checked on local processes
    run = _summarise(_rows(12))
    lp = load_problem(ROOT / "problems" / "lma_cn60_worn.yaml")
    _FAILING.clear()
    _FAILING.update({pid: ["no_conformal_patch"] for pid in run.table.id})
    out = front.confirm_knee(run, lp, progress=lambda *_: None, report=_worker_report, workers=3, folder=tmp_path)
    check = out.summary["knee_bem"]
    # 8 candidates in batches of 3, 3 and 2, in the serial order; none passes: the first stays, unconfirmed
    serial = front.confirm_knee(run, lp, progress=lambda *_: None, report=_Report(dict(_FAILING)))
    assert check["checked"] == serial.summary["knee_bem"]["checked"] and len(check["checked"]) == 8
    assert check["confirmed"] is None and out.knee == run.knee
    assert (tmp_path / "knee" / "summary.json").read_text() == run.knee
    assert sorted(p.name for p in tmp_path.iterdir()) == ["knee"]


def test_a_failed_check_leaves_no_candidate_report_behind(tmp_path, monkeypatch):
    from rpo.problem import front

    monkeypatch.setattr(front, "_bem_report", _worker_report)
    run = _summarise(_rows(12))
    lp = load_problem(ROOT / "problems" / "lma_cn60_worn.yaml")
    second = front._next_candidates(run, run.table.usable.to_numpy(bool), 2)[1]
    _FAILING.clear()
    _FAILING.update({run.knee: ["no_conformal_patch"], second: ["raise"]})
    with pytest.raises(RuntimeError, match=f"report of {second} failed"):
        front.confirm_knee(run, lp, progress=lambda *_: None, report=_worker_report, workers=2, folder=tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_the_knee_of_the_whole_front_is_checked_but_not_passed_over():
    from rpo.problem.front import confirm_knee

    results = _rows(9)
    for r, _ in results:
        r["goals_met"] = False  # no design meets every goal: the knee is chosen on the whole front
    run = _summarise(results)
    assert run.summary["knee_among"] == "front"
    lp = load_problem(ROOT / "problems" / "lma_cn60_worn.yaml")
    report = _Report({run.knee: ["no_conformal_patch"]})
    out = confirm_knee(run, lp, progress=lambda *_: None, report=report, workers=3)
    check = out.summary["knee_bem"]
    assert report.calls == [run.knee] and out.knee == run.knee
    assert check["checked"] == [run.knee] and check["confirmed"] is None and check["rejected"] == {}
    assert check["unmet"] == {run.knee: ["no_conformal_patch"]}


def test_when_no_candidate_passes_the_bem_the_first_stays_the_knee_unconfirmed():
    from rpo.problem.front import confirm_knee

    run = _summarise(_rows(9))
    lp = load_problem(ROOT / "problems" / "lma_cn60_worn.yaml")
    everyone = {pid: ["no_conformal_patch"] for pid in run.table.id}
    report = _Report(everyone)
    out = confirm_knee(run, lp, progress=lambda *_: None, report=report)
    assert len(report.calls) == lp.problem.optimize.pareto.knee_candidates and out.knee == run.knee
    assert out.summary["knee_bem"]["confirmed"] is None
    assert set(out.summary["knee_bem"]["rejected"]) == set(report.calls)


def test_the_load_factor_is_filled_in_and_keeps_two_cases_apart():
    results = _rows(6)
    # two points equal in every verified objective and variable, but designed at different load factors
    twin = dict(results[0][0], id="y12c0.3s", load_compensation_factor=0.3)
    run = _summarise([*results, (twin, None)])
    t = run.table.set_index("id")
    assert t.load_compensation_factor[results[0][0]["id"]] == 0.2  # the problem's own, filled in
    assert t.load_compensation_factor["y12c0.3s"] == 0.3
    assert t.merged_into["y12c0.3s"] == ""  # a different decision: not a repeat


def test_the_summary_keeps_the_own_designs_error_beside_the_filled_in_factor():
    lp = load_problem(ROOT / "problems" / "lma_cn60_worn.yaml")
    worn = PeakPressure(6000.0, 6638.0, ("left", 9.0), 6, 6627.0)
    times = {"wall": 1.0, "own_design": 0.1, "weighted_chains": 0.5, "after_weighted_chains": 0.4}
    run = summarise(lp, _rows(6), {"f_rrd": 0.1}, 0.815, worn, times, 2, None)
    assert run.summary["own_design_rrd_error_pct"] == 0.815  # not the problem's factor (0.2)
    assert (run.table.load_compensation_factor == 0.2).all()


def test_the_command_names_each_candidate_passed_over_and_why():
    from rpo.cli.pareto import knee_check_lines
    from rpo.problem.front import KNEE_BOUND

    table = pd.DataFrame({"id": ["a", "b", "c"], "rrd_error_loaded_bem_pct": [2.08, 2.3, 1.96]})
    check = {"rejected": {"a": [KNEE_BOUND], "b": ["no_conformal_patch", KNEE_BOUND]}, "confirmed": "c", "unmet": {}}
    check["rrd_error_loaded_bound_pct"] = 2.0
    lines = knee_check_lines({"knee_bem": check, "knee_among": "usable", "knee": "c"}, table)
    assert len(lines) == 2
    assert lines[0] == (
        "  a: RRD error at the service load 2.08 % by the BEM, above the knee's bound of 2 % "
        "(optimize.pareto.knee_rrd_error_loaded_pct): not the knee"
    )
    assert "not by the BEM (no_conformal_patch); also RRD error at the service load 2.30 %" in lines[1]
    # none confirmed: said, with the bound
    check = {**check, "confirmed": None}
    last = knee_check_lines({"knee_bem": check, "knee_among": "usable", "knee": "a"}, table)[-1]
    assert last == (
        "  the knee a is not confirmed by the BEM: no candidate checked meets every goal "
        "and the bound of 2 % under load"
    )
    # the knee of the whole front: checked, not passed over
    front = {"rejected": {}, "unmet": {"a": ["no_conformal_patch"]}, "confirmed": None}
    front["rrd_error_loaded_bound_pct"] = None
    (line,) = knee_check_lines({"knee_bem": front, "knee_among": "front", "knee": "a"}, table)
    assert "the knee a (no design meets every goal" in line and line.endswith("no_conformal_patch")
