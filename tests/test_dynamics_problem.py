"""Dynamics problems and the dynamics block: validation, the switch panel, the CLI run on a short track."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from rpo.cli import main
from rpo.errors import ProblemFileError, SolveError
from rpo.problem.dynamics import load_dynamics
from rpo.problem.dynamics_verify import track_case
from rpo.track import SIDES

ROOT = Path(__file__).resolve().parents[1]
DYNAMICS_PROBLEMS = [
    p for p in sorted((ROOT / "problems").glob("*.yaml")) if "design_problem" in (yaml.safe_load(p.read_text()) or {})
]


@pytest.mark.parametrize("path", DYNAMICS_PROBLEMS, ids=[p.stem for p in DYNAMICS_PROBLEMS])
def test_shipped_dynamics_problems_validate(path):
    lp, spec, name = load_dynamics(path)
    assert lp.pair().rail_left.kind == "rail"
    case = track_case(spec)
    assert case.layout.length == pytest.approx(spec.track.length * 1e3)


def test_dynamics_problem_errors_name_the_field(tmp_path):
    f = tmp_path / "d.yaml"
    f.write_text("schema_version: 1\nname: x\ndesign_problem: nowhere.yaml\ndynamics: {speed: 120}\n")
    with pytest.raises(ProblemFileError, match="design_problem"):
        load_dynamics(f)
    f.write_text(
        f"schema_version: 1\nname: x\ndesign_problem: {ROOT / 'problems' / 'lma_cn60_worn.yaml'}\n"
        "dynamics: {speed: -5}\n"
    )
    # the message says what kind of file it is: a dynamics problem, not a design problem
    with pytest.raises(ProblemFileError, match=r"^invalid dynamics problem: .*d\.yaml:4: dynamics\.speed: "):
        load_dynamics(f)
    f.write_text("schema_version: 1\nname: x\nname: y\ndesign_problem: nowhere.yaml\n")
    with pytest.raises(ProblemFileError, match=r"^invalid dynamics problem: .*d\.yaml:3: name: given twice"):
        load_dynamics(f)


def _summary(force_new: float, wear_new: float) -> dict:
    """A dynamics summary of one route (old: 40 kN on both rails, wear number 100 N; new as given on the right)."""
    from rpo.dynamics.verify import CRITERIA

    def rail(force: float, wear: float) -> dict:
        v = {m: {"old": 1.0, "new": 1.0, "ratio": 1.0, "ratio_range": [1.0, 1.0], "seeds": [1, 2]} for m in CRITERIA}
        v["max_lateral_force_n"] = {
            "old": 4e4,
            "new": force,
            "ratio": force / 4e4,
            "ratio_range": [0.9, 1.1],
            "seeds": [1, 2],
        }
        v["mean_wear_index_n"] = {
            "old": 100.0,
            "new": wear,
            "ratio": wear / 100.0,
            "ratio_range": [0.8, 1.3],
            "seeds": [1, 2],
        }
        return v

    return {
        "routes": {"through": {"left": rail(4e4, 100.0), "right": rail(force_new, wear_new)}},
        "verdict": {"criteria": list(CRITERIA)},
        "wall_time_s": 1.0,
    }


def test_unmet_verdicts_name_the_route_rail_metric_and_values():
    from rpo.problem.dynamics import unmet_verdicts

    assert unmet_verdicts(_summary(3.9e4, 90.0)) == []
    assert unmet_verdicts({"verdict": None}) == []  # stock rails only: nothing judged
    (line,) = unmet_verdicts(_summary(3.9e4, 120.0))
    assert line == (
        "dynamics through route, right rail: mean_wear_index_n worse on the new rails "
        "(new 120 vs old 100, new/old 1.200, 0.800..1.300 over the seeds)"
    )
    assert len(unmet_verdicts(_summary(4.2e4, 120.0))) == 2


@pytest.mark.parametrize(("wear_new", "code"), [(90.0, 0), (120.0, 3)])
def test_rpo_dynamics_exit_status_follows_the_verdicts(tmp_path, monkeypatch, capsys, wear_new, code):
    """A criterion the new rails fail ends `rpo dynamics` with 3 naming it (results written)."""
    from types import SimpleNamespace

    import rpo.problem.dynamics as dyn

    f = tmp_path / "d.yaml"
    f.write_text(
        f"schema_version: 1\nname: fake\ndesign_problem: {ROOT / 'problems' / 'lma_cn60_worn.yaml'}\n"
        "dynamics: {rails: stock, critical_speed: false}\n"
    )
    fake = SimpleNamespace(summary=_summary(3.9e4, wear_new))
    monkeypatch.setattr(dyn, "solve_dynamics", lambda *a, **k: fake)
    monkeypatch.setattr(dyn, "write_dynamics", lambda run, folder: None)
    out = tmp_path / "out"
    assert main(["dynamics", str(f), "--out", str(out)]) == code
    err = capsys.readouterr().err
    assert ("through route, right rail: mean_wear_index_n worse" in err) == (code == 3)
    assert (out / "summary.json").is_file()  # published before the exit


@pytest.mark.parametrize("integrator", ["cvodes", "rk45"])
def test_rpo_dynamics_cli_short_tangent(tmp_path, integrator):
    """`rpo dynamics` end to end on 40 m of tangent, single bogie, stock rails, two seeds in two processes,
    compiled (one task per field) and batched RK45 (one task per route): files, columns, summary keys."""
    f = tmp_path / "d.yaml"
    f.write_text(
        f"schema_version: 1\nname: short\ndesign_problem: {ROOT / 'problems' / 'lma_cn60_worn.yaml'}\n"
        "dynamics: {model: bogie, speed: 100, track: {kind: tangent, length: 40}, rails: stock, "
        f"irregularities: {{seeds: [3, 4]}}, critical_speed: false, output_step: 0.01, workers: 2, "
        f"integrator: {integrator}}}\n"
    )
    out = tmp_path / "out"
    assert main(["dynamics", str(f), "--out", str(out)]) == 0
    assert not (out / ".dynamics.csv.rest").exists()  # the rows written beside the figures are in the table
    df = pd.read_csv(out / "dynamics.csv")
    assert (df.groupby(["seed", "wheelset"]).size() == df.groupby(["seed", "wheelset"]).time.nunique()).all()
    for c in (
        "route",
        "rail",
        "seed",
        "wheelset",
        "time",
        "x",
        "y_w",
        "lateral_force_left",
        "vertical_force_right",
        "wear_index_left",
        "track_shift_force",
        "flange_angle_left",
        "acc_lat_bogie",
    ):
        assert c in df.columns
    assert set(df.rail) == {"old"} and set(df.wheelset) == {1, 2} and set(df.seed) == {3, 4}
    # vertical loads of a wheelset balance the static axle load (no vertical dynamics): Q_L + Q_R = 2 Q0
    q = df.vertical_force_left + df.vertical_force_right
    assert np.allclose(q, q.iloc[0], rtol=1e-5)  # CSV keeps 6 significant digits
    s = json.loads((out / "summary.json").read_text())
    for key in ("routes", "convergence", "vehicle", "critical_speed_kmh", "verdict", "wall_time_s"):
        assert key in s
    assert s["vehicle"]["source"]
    for side in ("left", "right"):
        for key in (
            "max_lateral_force_n",
            "max_derailment_quotient",
            "max_track_shift_force_n",
            "mean_wear_index_n",
            "rcf_damage_index",
            "rms_acc_lat_carbody",
            "comfort",
        ):
            v = s["routes"]["through"][side][key]
            assert v["seeds"] == [3, 4] and "old" in v and "new" not in v
    assert s["routes"]["through"]["left"]["max_lateral_force_n"]["old"] > 0
    assert (out / "dynamics_along_track_through.png").is_file()


def shifted_rails(lp):
    """A stand-in design task (module level: picklable for a worker): the problem's rails with their heads moved
    0.5 mm toward the field side (the contact moves with them)."""
    from rpo.profiles.profile import Profile

    pair = lp.pair()
    rails = [Profile(pair.rail(s).y + 0.5, pair.rail(s).z, "rail", "shifted", side=s) for s in SIDES]
    return pair.with_rails(*rails, keep_placement=True)


def test_rails_design_runs_the_design_as_a_task_beside_the_old_rails(tmp_path):
    """With `rails: design` and a design task, the new rails come from a worker while the old rails' field and
    passages run, and every passage of both rails is there; without a design task `rails: design` is refused."""
    from rpo.problem.dynamics_verify import solve_dynamics

    f = tmp_path / "d.yaml"
    f.write_text(
        f"schema_version: 1\nname: short\ndesign_problem: {ROOT / 'problems' / 'lma_cn60_worn.yaml'}\n"
        "dynamics: {model: bogie, speed: 100, track: {kind: tangent, length: 35}, rails: design, "
        "irregularities: {seeds: [3, 4]}, critical_speed: false, output_step: 0.01, workers: 2}\n"
    )
    lp, spec, _ = load_dynamics(f)
    run = solve_dynamics(lp, spec, progress=lambda _m: None, design=shifted_rails)
    made = sorted((r.passage.rail, r.passage.seed) for r in run.results)
    assert made == [("new", 3), ("new", 4), ("old", 3), ("old", 4)]
    by = {(r.passage.rail, r.passage.seed): r.table for r in run.results}
    # the new passages ran on the designed rails: the rail contact positions moved by the 0.5 mm shift
    shift = np.nanmedian(by[("new", 3)]["y_rail_left"] - by[("old", 3)]["y_rail_left"])
    assert abs(abs(shift) - 0.5) < 0.05
    with pytest.raises(SolveError, match="no designed rails"):
        solve_dynamics(lp, spec, progress=lambda _m: None)  # rails: design, but neither rails nor a design task


@pytest.mark.slow
def test_design_with_verify_dynamics(tmp_path):
    """`verify: {dynamics: true}` in a design problem: the design run also writes the dynamics outputs."""
    src = yaml.safe_load((ROOT / "problems" / "lma_cn60_worn.yaml").read_text())
    src["rail"] = {s: str(ROOT / "problems" / v) for s, v in src["rail"].items()}
    src["name"] = "verify_dyn"
    src["verify"] = {**src.get("verify", {}), "dynamics": True, "stress": False}
    src["dynamics"] = {
        "model": "bogie",
        "speed": 120,
        "track": {"kind": "turnout", "length": 60, "toe": 30},
        "irregularities": {"seeds": 1},
        "critical_speed": False,
        "convergence": False,
        "output_step": 0.01,
    }
    f = tmp_path / "p.yaml"
    f.write_text(yaml.safe_dump(src))
    out = tmp_path / "run"
    code = main(["design", str(f), "--out", str(out)])
    s = json.loads((out / "summary.json").read_text())
    # the old-vs-new verdicts are goals of the design run: exit 3 exactly when one of them (or a design goal)
    # is not met, results written
    dyn = {k: g for k, g in s["goals"].items() if k.startswith("dynamics_")}
    # a bogie model has no car body: its verdict has the wheel and track criteria, not the ride ones
    assert "dynamics_through_right_max_lateral_force_n_no_worse" in dyn
    assert "dynamics_through_max_track_shift_force_n_no_worse" in dyn
    assert code == (0 if all(g["met"] for g in s["goals"].values()) else 3)
    assert set(pd.read_csv(out / "dynamics.csv").rail) == {"old", "new"}
    assert s["dynamics"]["routes"]["through"]["right"]["max_lateral_force_n"]["new"] > 0
    assert (out / "dynamics_along_track_through.png").is_file()


@pytest.mark.slow
def test_rails_from_a_run_folder_round_trip(tmp_path):
    """`rails: {run: folder}` reads rail_left.csv / rail_right.csv; the worn rails written there and read back
    give the same passage as the worn rails themselves (new/old ratios 1 to the CSV's 9 digits)."""
    from rpo.problem import load_problem

    lp = load_problem(ROOT / "problems" / "lma_cn60_worn.yaml")
    run = tmp_path / "run"
    run.mkdir()
    pair = lp.pair()
    for side in ("left", "right"):
        r = pair.rail(side)
        pd.DataFrame({"y": r.y, "z": r.z, "removal": 0.0 * r.y}).to_csv(
            run / f"rail_{side}.csv", index=False, float_format="%.9g"
        )
    f = tmp_path / "d.yaml"
    f.write_text(
        f"schema_version: 1\nname: rt\ndesign_problem: {ROOT / 'problems' / 'lma_cn60_worn.yaml'}\n"
        "dynamics: {model: bogie, speed: 120, track: {kind: tangent, length: 35}, rails: {run: run}, "
        "irregularities: {seeds: 1}, critical_speed: false, output_step: 0.01}\n"
    )
    # the same rails: no criterion worse beyond the CSV's rounding, every ratio 1
    main(["dynamics", str(f), "--out", str(tmp_path / "out")])
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    for side in ("left", "right"):
        for key in ("max_lateral_force_n", "mean_wear_index_n", "max_track_shift_force_n"):  # a bogie: no car body
            assert s["routes"]["through"][side][key]["ratio"] == pytest.approx(1.0, rel=1e-4)  # 9-digit samples


def test_pareto_dynamics_runs_each_point_on_its_own_rails(monkeypatch):
    """`verify.dynamics` in rpo pareto: each point's rails become the new rails; its verdict and ratios per
    route and rail are reported under its id; a point whose dynamics fail says so."""
    from types import SimpleNamespace

    import rpo.problem.dynamics_verify as dv
    from rpo.errors import SolveError
    from rpo.problem import load_problem

    lp = load_problem(ROOT / "problems" / "lma_cn60_worn.yaml")
    rail = lp.pair().rail("left")
    seen = []

    def fake(lp_, spec, new=None, progress=None, workers=None):
        seen.append(float(new.rail("left").height(0.0)))
        if len(seen) == 2:
            raise SolveError("dynamics", "a wheelset left the contact table")
        s = _summary(3.9e4, 120.0)
        s["verdict"].update(worse=["through right rail: mean_wear_index_n"], new_no_worse=False)
        s["convergence"] = None
        return SimpleNamespace(summary=s)

    monkeypatch.setattr(dv, "solve_dynamics", fake)
    lowered = pd.DataFrame({"y": rail.y, "z": rail.z - 0.3})
    out = dv.pareto_dynamics(lp, {"a": {"left": lowered, "right": lowered}, "b": {"left": lowered}}, ["a", "b", "c"])
    assert seen == pytest.approx([float(rail.height(0.0)) - 0.3] * 2)  # the point's own rails; c has none
    assert set(out) == {"a", "b"} and "left the contact table" in out["b"]["error"]
    assert out["a"]["new_no_worse"] is False
    assert out["a"]["ratios"]["through"]["right"]["mean_wear_index_n"] == pytest.approx(1.2)


def test_the_emu_car_is_a_vehicle_of_the_dynamics_block(tmp_path):
    """`vehicle: emu_crh380a` runs the high-speed EMU car (docs/vehicles.md): its static wheel load carries the
    wheelsets, and the summary names the vehicle and its source."""
    from rpo.dynamics.vehicle import CRH380A

    f = tmp_path / "d.yaml"
    f.write_text(
        f"schema_version: 1\nname: emu\ndesign_problem: {ROOT / 'problems' / 'lma_cn60_worn.yaml'}\n"
        "dynamics: {vehicle: emu_crh380a, model: bogie, speed: 100, track: {kind: tangent, length: 40}, "
        "rails: stock, irregularities: {seeds: [3]}, critical_speed: false, output_step: 0.01, workers: 1}\n"
    )
    out = tmp_path / "out"
    assert main(["dynamics", str(f), "--out", str(out)]) == 0
    df = pd.read_csv(out / "dynamics.csv")
    # no vertical dynamics: the wheels of an axle carry twice the static wheel load (CSV: 6 significant digits)
    q = df.vertical_force_left + df.vertical_force_right
    assert np.allclose(q, 2.0 * CRH380A.wheel_load, rtol=1e-5)
    s = json.loads((out / "summary.json").read_text())
    assert "CRH380A" in json.dumps(s["vehicle"]) and s["vehicle"]["source"]


@pytest.mark.slow
def test_vertical_track_block_gives_the_wheelsets_a_bounce_dof(tmp_path):
    """`vertical_track: {}` runs every passage with a bounce DOF per wheelset on the lumped track
    (rpo.dynamics.vertical): through the switch panel the rails' rise changes as the blade takes the load and its
    lowering runs out, and the axle load follows; the summary names the track's values and no longer lists
    vertical dynamics as left out.  (A 60 m turnout without irregularities: ~100 s.)"""
    from rpo.dynamics.vehicle import CRH380A
    from rpo.dynamics.vertical import VerticalTrack

    f = tmp_path / "d.yaml"
    f.write_text(
        f"schema_version: 1\nname: emu\ndesign_problem: {ROOT / 'problems' / 'lma_cn60_worn.yaml'}\n"
        "dynamics: {vehicle: emu_crh380a, model: bogie, speed: 100, rails: stock, critical_speed: false, "
        "track: {kind: turnout, length: 60, toe: 26, station_spacing: 0.2}, convergence: false, "
        "irregularities: {level: none, seeds: [1]}, output_step: 0.005, workers: 1, vertical_track: {}}\n"
    )
    out = tmp_path / "out"
    assert main(["dynamics", str(f), "--out", str(out)]) == 0
    df = pd.read_csv(out / "dynamics.csv")
    q = (df.vertical_force_left + df.vertical_force_right) / (2.0 * CRH380A.wheel_load)
    before, panel = df.x < 25.0, (df.x > 26.0) & (df.x < 26.0 + 7.1)
    # plain rail without irregularities: the static load (CSV: 6 significant digits)
    assert np.allclose(q[before], 1.0, atol=1e-5)
    # in the panel the blade's rise moves the load by percent (measured -6.1 % / +2.7 %, 5.5 m past the toe);
    # 1 % is far above the plain rail's 1e-6 and far below what was measured
    assert q[panel].min() < 0.99 and q[panel].max() > 1.01
    assert q.mean() == pytest.approx(1.0, abs=5e-3)  # it keeps the static load on average
    s = json.loads((out / "summary.json").read_text())
    assert s["vertical_track"]["stiffness_n_per_mm"] == VerticalTrack.stiffness
    assert not any(item.startswith("vertical dynamics") for item in s["left_out"])


@pytest.mark.slow
def test_plain_track_results_converge_in_the_table_step(tmp_path):
    """The contact tables' y_w step on plain track: the EMU car on the lateral track on the worn CN60 rails, an
    R 800 m curve at 120 km/h (0.74 m/s² cant deficiency, flange contact on the outer wheels), seed 1.  Every
    EN 14363 force, Y/Q, ΣY, Tγ and ride value at the default 0.1 mm lies within 0.6 % of its value at 0.025 mm
    (measured at most 0.45 %, the outer wheel's peak lateral force: the linear interpolation's error at the
    tables' kinks, of the order of the step's share of a kink's width); the inner (left) rail's RCF index too
    (0.24 %).  The outer rail's RCF index is left out: the WLRM damage function's own kinks (15, 65, 175 N) turn
    0.3 % in its Tγ into 4.6 % (docs/dynamics.md §3)."""
    from rpo.problem.dynamics_verify import solve_dynamics
    from rpo.problem.schema import DynamicsSpec

    f = tmp_path / "curve.yaml"
    f.write_text(
        f"schema_version: 1\nname: curve\ndesign_problem: {ROOT / 'problems' / 'lma_cn60_worn.yaml'}\n"
        "dynamics: {vehicle: emu_crh380a, model: vehicle, speed: 120.0, friction: 0.4, rails: stock,\n"
        "  track: {kind: curve, radius: 800.0, cant: 100.0, transition: 60.0, arc: 100.0, lead: 40.0, trail: 20.0},\n"
        "  irregularities: {level: low, seeds: 1}, lateral_track: {}, y_max: 20.0, critical_speed: false}\n"
    )
    lp, spec, _ = load_dynamics(f)
    runs = {
        step: solve_dynamics(
            lp, DynamicsSpec.model_validate({**spec.model_dump(), "y_step": step}), progress=lambda _m: None, workers=1
        )
        for step in (0.1, 0.025)
    }
    coarse, fine = (runs[s].summary["routes"]["through"] for s in (0.1, 0.025))
    metrics = ["max_lateral_force_n", "max_derailment_quotient", "max_track_shift_force_n", "mean_wear_index_n",
               "rms_acc_lat_carbody", "comfort"]  # fmt: skip
    for side in SIDES:
        for m in metrics + (["rcf_damage_index"] if side == "left" else []):
            assert coarse[side][m]["old"] == pytest.approx(fine[side][m]["old"], rel=6e-3), (side, m)
