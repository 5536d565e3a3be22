"""The verified front of a ``rpo pareto`` sweep: the rows' table, its ParetoSet, the knee, the summary and the
published folder (pareto.csv, profiles, figures, summary.json, the knee's report)."""

from __future__ import annotations

import shutil
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd

from rpo.errors import SolveError
from rpo.optimize.pareto_set import (
    HV_REFERENCE,
    ParetoSet,
    constant_columns,
    duplicates,
    normalised_hypervolume,
)
from rpo.problem.design_range import at_case
from rpo.problem.loader import LoadedProblem
from rpo.problem.peak_pressure import PeakPressure
from rpo.problem.population_run import PARETO_COLUMNS as POPULATION_COLUMNS
from rpo.problem.population_run import POPULATION_OBJECTIVE, POPULATION_RESOLUTION, with_fleet
from rpo.problem.sweep_log import into_log
from rpo.problem.workers import InProcess, LocalProcesses

__all__ = [
    "ParetoRun",
    "PARETO_COLUMNS",
    "OBJECTIVES",
    "FRONT",
    "SKIPPED",
    "KNEE_BOUND",
    "front_objectives",
    "front_statistics",
    "merged_into",
    "summarise",
    "choose_knee",
    "confirm_knee",
    "check_goals",
    "write_pareto",
]

#: the NLP terms of each row (minimised by the NLP, in pareto.csv; the front is judged on :data:`FRONT`)
OBJECTIVES = ("f_rrd", "f_conicity", "f_stress", "f_removal")
#: columns of pareto.csv (followed by the optimal variables, ``x.<name>``)
PARETO_COLUMNS = (
    "id",
    "kind",
    "design_range_mm",
    "load_compensation_factor",
    "w_rrd",
    "w_conicity",
    "w_stress",
    "w_removal",
    "eps_rrd",
    "eps_conicity",
    "eps_stress",
    "eps_removal",
    "f_rrd",
    "f_conicity",
    "f_stress",
    "f_removal",
    "f_conformity",
    "merged_into",
    "verified_rrd_error_pct",
    "verified_rrd_error_design_pct",
    "verified_rrd_error_loaded_pct",
    "rrd_error_loaded_bem_pct",
    "verified_conicity_3mm",
    "conicity_distance",
    "verified_p_max_mpa",
    "verified_p_max_kp_mpa",
    "verified_p_max_fine_mpa",
    "verified_p_max_at_y_w",
    "verified_p_max_side",
    "p_max_below_worn_pct",
    "removal_area_mm2",
    "max_removal_mm",
    "min_removal_mm",
    "goals_met",
    "goals_unmet",
    "p_max_goal_met",
    *POPULATION_COLUMNS,
    "usable",
    "status",
    "iterations",
    "wall_time_s",
    "verify_time_s",
    "finished_s",
    "disagrees",
    "nondominated",
)
#: the front's objectives: (pareto.csv column, sense: +1 minimised / -1 maximised, figure label); every one is a
#: verified figure (the design range is the decision the verified design meets its goals over)
FRONT = (
    ("verified_rrd_error_pct", 1, "RRD error [%]"),
    ("conicity_distance", 1, "|λ − λ*| 3 mm [-]"),
    ("verified_p_max_mpa", 1, "p_max BEM [MPa]"),
    ("removal_area_mm2", 1, "area [mm²]"),
    ("max_removal_mm", 1, "deepest cut [mm]"),
    ("design_range_mm", -1, "range [mm]"),
    ("verified_rrd_error_loaded_pct", 1, "RRD loaded [%]"),
)
#: below these ranges over the front an objective counts as constant (reported, left out of the figures and the
#: normalised hypervolume): the printed resolution of each figure (RRD errors to 0.001 %, conicity to 1e-4,
#: BEM pressure to 1 MPa, area to 0.01 mm², depth to 1 µm, the design ranges are given to 0.001 mm)
CONSTANT_BELOW = {
    "verified_rrd_error_pct": 1e-3,
    "conicity_distance": 1e-4,
    "verified_p_max_mpa": 1.0,
    "removal_area_mm2": 1e-2,
    "max_removal_mm": 1e-3,
    "design_range_mm": 1e-3,
    "verified_rrd_error_loaded_pct": 1e-3,
    POPULATION_OBJECTIVE[0]: POPULATION_RESOLUTION,
}
#: two points are one design (merged) when their front objectives agree within this relative tolerance and
#: their variables within :data:`MERGE_X_ATOL` (times max(1, |x|)): the verification of one design is
#: deterministic, so a design reached twice (two warm starts, Ipopt's tolerance ~1e-6 relative in the variables)
#: agrees far inside both, while distinct designs of a front differ in their third digit
MERGE_F_RTOL = 1e-4
MERGE_X_ATOL = 1e-3
#: y_w step of the knee's loaded check by the BEM [mm] (1 mm: 25 positions a rail on ±12 mm, about a minute)
KNEE_BEM_STEP = 1.0
#: the reason a knee candidate is passed over for its RRD error under load (``knee_bem.rejected``)
KNEE_BOUND = "knee_rrd_error_loaded_pct"
#: NLP vs verification: RRD error [percentage points] and conicity [-] beyond which a point is flagged
RRD_TOLERANCE_PCT = 1.0
CONICITY_TOLERANCE = 0.005
#: the stress goal of a usable design: largest BEM p_max (both cell sizes) this far below the worn rail's [%]
STRESS_GOAL_PCT = 10.0
#: status (prefix) of an ε level not solved because a looser level of its chain ended infeasible or its bound is
#: inactive (rpo.problem.sweep.solve_chain)
SKIPPED = "skipped"


@dataclass(frozen=True)
class ParetoRun:
    """Rows of the sweep, the ParetoSet of verified objectives, the knee and the profiles of each point."""

    table: pd.DataFrame
    front: ParetoSet
    knee: str | None
    profiles: dict[str, dict[str, pd.DataFrame]]
    chosen: dict[str, tuple]
    summary: dict
    #: the folder of the knee's design report, its loaded goals judged by the BEM (:func:`confirm_knee` with a
    #: folder; None before)
    knee_report: Path | None = None


def summarise(
    lp: LoadedProblem, results: list, goal, own, worn: PeakPressure, times: dict, workers: int, scheduler: str | None
) -> ParetoRun:
    """The table, the verified front, the knee and the summary of a finished sweep."""
    rows = [r for r, _ in results]
    profiles = {r["id"]: p for r, p in results if p is not None}
    chosen = {r["id"]: r.pop("chosen") for r in rows if "chosen" in r}
    table = pd.DataFrame(rows)
    for c in PARETO_COLUMNS:
        if c not in table:
            table[c] = np.nan
    comp = lp.problem.design.load_compensation
    own_factor = np.nan if comp is None else comp.factor
    table["load_compensation_factor"] = table.load_compensation_factor.astype(float).fillna(own_factor)
    xcols = sorted(c for c in table.columns if c.startswith("x."))
    table["merged_into"] = merged_into(table, xcols)
    front = _front(table, lp, xcols)
    nd = front.nondominated()
    table["nondominated"] = nd
    table["disagrees"] = _disagrees(table, lp)
    meets = _flag(table, "goals_met")
    usable = meets & _flag(table, "p_max_goal_met")
    table["usable"] = usable
    knee, knee_among = choose_knee(front, usable, meets)
    skipped = table.status.astype(str).str.startswith(SKIPPED).to_numpy(bool)
    start = (table.kind.astype(str) == "start").to_numpy(bool)
    summary = {
        "problem": lp.problem.name,
        "points": int(len(table)),
        "verified": int(np.isfinite(table.verified_rrd_error_pct.to_numpy(float)).sum()),
        # a start design has no NLP terms (it is not solved) and fails only when its verification does
        "failed": int(
            (~np.isfinite(table.f_rrd.to_numpy(float)) & ~skipped & ~start).sum()
            + (start & ~np.isfinite(table.verified_rrd_error_pct.to_numpy(float))).sum()
        ),
        "start_designs": int(start.sum()),
        "skipped": int(skipped.sum()),
        "nondominated": int(nd.sum()),
        "nondominated_removal_only": int((nd & (table.min_removal_mm.to_numpy(float) >= -0.01)).sum()),
        **_goal_counts(meets, usable, nd),
        "goal_constraints": goal,
        "own_design_rrd_error_pct": own,
        "knee": knee,
        "knee_among": knee_among,
        "merged": int((table.merged_into != "").sum()),
        **front_statistics(front),
        "objectives": list(front.objectives),
        "wall_time_s": times["wall"],
        # where the time goes: the own design (goal bounds), the weighted chains' end and the rest (wall; the
        # verifications overlap both), and the sums over the points of the Ipopt and verification times (CPU of
        # the workers, roughly)
        "time_s": {
            "own_design": times["own_design"],
            "weighted_chains": times["weighted_chains"],
            "after_weighted_chains": times["after_weighted_chains"],
            "nlp_sum": float(np.nansum(table.wall_time_s.to_numpy(float))),
            "verify_sum": float(np.nansum(table.verify_time_s.to_numpy(float))),
        },
        "workers": workers,
        "scheduler": scheduler,
    }
    summary["worn_p_max"] = {
        "kp_mpa": worn.kp,
        "bem_mpa": worn.bem,
        "bem_at": list(worn.bem_at),
        "bem_half_grid_mpa": worn.bem_fine,
        "bem_positions": worn.bem_positions,
        "load_n": lp.problem.verify.load,
    }
    if knee is not None:
        summary["knee_row"] = {k: _plain(v) for k, v in table[table.id == knee].iloc[0].items()}
    return ParetoRun(table[list(PARETO_COLUMNS) + xcols], front, knee, profiles, chosen, summary)


def _flag(table: pd.DataFrame, column: str) -> np.ndarray:
    """A boolean column of pareto.csv as an array, missing values false."""
    return table[column].astype("boolean").fillna(False).to_numpy(bool)


def _goal_counts(meets: np.ndarray, usable: np.ndarray, nd: np.ndarray) -> dict:
    """The summary's counts of the designs meeting every goal (and the stress goal), of all and non-dominated."""
    return {
        "goals_met": int(meets.sum()),
        "usable": int(usable.sum()),
        "nondominated_goals_met": int((nd & meets).sum()),
        "nondominated_usable": int((nd & usable).sum()),
    }


def choose_knee(front: ParetoSet, usable: np.ndarray, meets: np.ndarray) -> tuple[str | None, str | None]:
    """The knee of the front and the set it was chosen among.

    Among the non-dominated designs that are usable (every goal of the problem and the stress goal), else
    among those that meet the problem's goals, else on the whole front; ``(None, None)`` without a front.
    Returns ``(id, "usable" | "goals_met" | "front")``.
    """
    nd = front.nondominated()
    if not nd.any():
        return None, None
    tiers = (("usable", usable), ("goals_met", meets), ("front", None))
    among, mask = next((t, m) for t, m in tiers if m is None or (nd & m).any())
    return front.ids[front.knee(mask)[0]], among


def _plain(v):
    if isinstance(v, np.generic):
        return v.item()
    return v


def front_objectives(table: pd.DataFrame) -> np.ndarray:
    """The verified objectives of :data:`FRONT` (and the fleet's, :func:`with_fleet`) from a pareto.csv table, all
    minimised (maximised ones negated)."""
    return np.column_stack([sense * table[col].to_numpy(float) for col, sense, _ in with_fleet(FRONT, table)])


def _front(table: pd.DataFrame, lp: LoadedProblem, xcols: list[str]) -> ParetoSet:
    """The verified objectives as a ParetoSet: F = :func:`front_objectives`, G the grinding limits and merging.

    The stress objective is the BEM p_max of the verification (``verified_p_max_mpa``); where a design's
    contact reaches a rail corner it is an elastic singularity whose value grows as the cells shrink (the
    half-grid check ``verified_p_max_fine_mpa`` shows it), so such a design scores badly, as it should.
    A point merged into an earlier equal one (``merged_into``) is not a design of its own: it is kept in the
    table, out of the front (its merge constraint is violated).
    """
    F = front_objectives(table)
    merged = table.merged_into.fillna("").astype(str).to_numpy() != ""
    # constraints (<= 0): removal only (>= -0.01 mm), the largest removal depth, not a repeat of another point
    G = np.column_stack(
        [
            -0.01 - table.min_removal_mm.to_numpy(float),
            table.max_removal_mm.to_numpy(float) - lp.problem.grinding.max_removal,
            np.where(merged, 1.0, -1.0),
        ]
    )
    G = np.where(np.isfinite(G), G, 1.0)
    return ParetoSet(
        tuple(table.id),
        table[xcols].to_numpy(float) if xcols else np.zeros((len(table), 0)),
        F,
        G,
        tuple(col for col, _, _ in with_fleet(FRONT, table)),
    )


def merged_into(table: pd.DataFrame, xcols: list[str]) -> np.ndarray:
    """Per row the id of the earlier verified row it repeats (:func:`duplicates`, :data:`MERGE_F_RTOL`), or ``""``."""
    X = table[[*xcols, "design_range_mm", "load_compensation_factor"]].to_numpy(float)
    dup = duplicates(front_objectives(table), np.nan_to_num(X, nan=0.0), MERGE_F_RTOL, MERGE_X_ATOL)
    ids = table.id.to_numpy(str)
    return np.array([ids[j] if j >= 0 else "" for j in dup], dtype=object)


def front_statistics(front: ParetoSet) -> dict:
    """Constant objectives, ideal, nadir and the normalised hypervolume of the verified non-dominated front."""
    nd = front.nondominated()
    if not nd.any():
        return {"constant_objectives": [], "hypervolume_normalised": 0.0, "ideal": None, "nadir": None}
    F = front.F[nd]
    tol = np.array([CONSTANT_BELOW[c] for c in front.objectives])
    const = constant_columns(F, tol)
    ideal, nadir = F.min(axis=0), F.max(axis=0)
    ideal, nadir = np.where(const, 0.0, ideal), np.where(const, 0.0, nadir)  # left out of the volume
    return {
        "constant_objectives": [c for c, k in zip(front.objectives, const, strict=True) if k],
        "hypervolume_normalised": normalised_hypervolume(F, ideal, nadir),
        "hypervolume_reference": f"{HV_REFERENCE:g} per objective scaled to [0, 1] between ideal and nadir",
        # in the minimised sense of front_objectives (the design range negated)
        "ideal": dict(zip(front.objectives, F.min(axis=0).tolist(), strict=True)),
        "nadir": dict(zip(front.objectives, F.max(axis=0).tolist(), strict=True)),
    }


def _disagrees(table: pd.DataFrame, lp: LoadedProblem) -> np.ndarray:
    """NLP vs verification: forward ΔR off ΔR* by f1 > 1 %, or the conicity outside the window by > 0.005 more."""
    lo, hi = lp.problem.goals.conicity_3mm
    con = table.verified_conicity_3mm.to_numpy(float)
    dist = np.maximum(lo - con, 0.0) + np.maximum(con - hi, 0.0)
    # the DAE makes the rigid ΔR equal to ΔR*: the forward check against ΔR* should be ~0
    bad = table.verified_rrd_error_design_pct.to_numpy(float) > RRD_TOLERANCE_PCT
    bad |= dist - table.f_conicity.to_numpy(float) > CONICITY_TOLERANCE
    return np.where(np.isfinite(con), bad, False)


def check_goals(run: ParetoRun) -> None:
    """Raise SolveError when no point could be verified (nothing to choose from)."""
    if run.summary["verified"] == 0:
        raise SolveError("pareto", "no sweep point reached a verified design; see pareto.csv for each status")


def _bem_report(lp: LoadedProblem, pid: str, y_end: float, factor: float, chosen, out: Path | None) -> dict:
    """The full ``rpo design`` run of point ``pid`` at its design range ``y_end`` [mm] and load compensation
    ``factor`` [-] (NaN: the problem's), its loaded goals judged by the BEM (every :data:`KNEE_BEM_STEP` mm);
    ``chosen`` is the point's design choice from the sweep (or None).  Writes the run's files into the new folder
    ``out`` (when given; the design itself holds CasADi expressions and stays in the process) and returns its
    summary."""
    from rpo.problem.run import solve, write

    knee_lp = at_case(lp, y_end if np.isfinite(y_end) else None, factor if np.isfinite(factor) else None)
    verify = knee_lp.problem.verify.model_copy(update={"loaded_bem_step": KNEE_BEM_STEP})
    knee_lp = replace(knee_lp, problem=knee_lp.problem.model_copy(update={"verify": verify}))
    with into_log(f"knee report {pid}"):
        design = solve(knee_lp, progress=lambda *_: None, chosen=chosen)
        if out is not None:
            out.mkdir(parents=True)
            write(design, knee_lp, out)
    return design.summary


def _next_candidates(run: ParetoRun, mask: np.ndarray, k: int) -> list[str]:
    """The next ``k`` knees of the non-dominated designs in ``mask``, each the knee of the set without the ones
    before it: the candidates a serial confirmation would check if each were passed over."""
    nd, out = run.front.nondominated(), []
    mask = mask.copy()
    while len(out) < k and (nd & mask).any():
        pid = run.front.ids[run.front.knee(mask)[0]]
        out.append(pid)
        mask &= np.asarray(run.front.ids) != pid
    return out


def confirm_knee(
    run: ParetoRun,
    lp: LoadedProblem,
    progress=print,
    report=_bem_report,
    workers: int = 1,
    folder: Path | None = None,
) -> ParetoRun:
    """The knee confirmed by the BEM: its full design report with the loaded goals judged by the half-space BEM.

    A knee chosen among the designs meeting every goal (by Kik-Piotrowski, as the whole front is judged) that
    misses a goal by the BEM is not one: its row is marked (``goals_met`` false, ``goals_unmet`` naming the goal
    and the model), the counts are recounted, and the next knee of the same set is checked, up to
    ``optimize.pareto.knee_candidates`` designs.  With ``optimize.pareto.knee_rrd_error_loaded_pct`` a candidate
    whose RRD error at ``verify.load`` by the BEM is above that bound is passed over too (it still meets the
    problem's goals: its row keeps them).  Every candidate's BEM figure is in the column
    ``rrd_error_loaded_bem_pct``.  When none passes, the first stays the knee and the summary says so
    (``knee_bem.confirmed`` null).  The front's goals are judged by Kik-Piotrowski (a BEM check costs 20-60 s a
    design); the BEM can find a conformal patch KP does not (the flagship's ±10 mm start design at 83.4 kN: the
    widest patch 1.28 x its Hertz width by the BEM, 1.19 x by KP, limit 1.25 x).

    ``workers`` candidates are checked at once on local processes, the next ones in the order a serial check
    would take them; a candidate after the first accepted one is dropped unread, so the outcome is the serial
    one.  ``report(lp, id, y_end, factor, chosen, out) -> summary`` makes a report (another than the default runs
    in this process, in the same batches).  With ``folder`` each candidate's report is written into
    ``folder/knee_candidates/<id>``; the knee's is then moved to ``folder/knee`` (``knee_report``), the others
    removed (also when a check fails).  A candidate computed beside an accepted one is waited for and dropped.
    """
    if run.knee is None or "knee_bem" in run.summary:
        return run
    table = run.table.copy()
    table["goals_unmet"] = table.goals_unmet.astype(object)
    spec = lp.problem.optimize.pareto
    bound = spec.knee_rrd_error_loaded_pct
    load_key = f"{float(lp.problem.verify.load):g}"
    nd = run.front.nondominated()
    among = run.summary["knee_among"]
    filtered = among in ("usable", "goals_met")
    passed_over = np.zeros(len(table), bool)
    rejected: dict[str, list[str]] = {}
    first = accepted = None
    rows = table.set_index("id")
    left = spec.knee_candidates
    workers = max(workers, 1)
    in_among = _flag(table, among) if filtered else None
    batch = _next_candidates(run, in_among, min(workers, left)) if filtered else [run.knee]
    local = workers > 1 and filtered and report is _bem_report  # a stand-in report runs here, in batches too
    try:
        with LocalProcesses(workers) if local else InProcess(lambda *_: None, 0) as pool:
            while batch and accepted is None:
                progress(f"  knee candidates {', '.join(batch)}: loaded goals by the half-space BEM ...")
                futures = [
                    pool.submit(
                        report,
                        lp,
                        pid,
                        float(rows.loc[pid, "design_range_mm"]),
                        float(rows.loc[pid, "load_compensation_factor"]),
                        run.chosen.get(pid),
                        None if folder is None else folder / "knee_candidates" / pid,
                    )
                    for pid in batch
                ]
                left -= len(batch)
                for pid, fut in zip(batch, futures, strict=True):
                    report_summary = fut.result()
                    first = first or (pid, report_summary)
                    row = (table.id == pid).to_numpy()
                    loaded = float(report_summary["loaded_bem"]["rrd_error_pct_loaded"][load_key])
                    table.loc[row, "rrd_error_loaded_bem_pct"] = loaded
                    unmet = [k for k, g in report_summary["goals"].items() if not g["met"]]
                    over = bound is not None and not loaded <= bound
                    if not unmet and not over:
                        accepted = (pid, report_summary)
                        break
                    rejected[pid] = unmet + ([KNEE_BOUND] if over else [])
                    if not filtered:  # a knee of the whole front meets no goal set: it stays, unconfirmed
                        batch = []
                        break
                    passed_over |= row
                    if unmet:
                        table.loc[row, "goals_met"] = False
                        table.loc[row, "usable"] = False
                        table.loc[row, "goals_unmet"] = " ".join(f"{k}(BEM)" for k in unmet)
                else:
                    mask = _flag(table, among) & ~passed_over
                    batch = _next_candidates(run, mask, min(workers, left))
    except BaseException:
        if folder is not None:  # no report of a check that did not end is left in the run's folder
            shutil.rmtree(folder / "knee_candidates", ignore_errors=True)
        raise
    knee, knee_summary = accepted or first
    knee_report = None
    if folder is not None:
        knee_report = folder / "knee"
        (folder / "knee_candidates" / knee).rename(knee_report)
        shutil.rmtree(folder / "knee_candidates")
    meets = _flag(table, "goals_met")
    usable = _flag(table, "usable")
    summary = {**run.summary, **_goal_counts(meets, usable, nd), "knee": knee}
    summary["knee_row"] = {k: _plain(v) for k, v in table[table.id == knee].iloc[0].items()}
    summary["knee_bem"] = {
        "checked": [*rejected, *([knee] if accepted else [])],
        "confirmed": knee if accepted else None,
        # the knee of the whole front (no design meets every goal) is checked but never passed over
        "rejected": rejected if filtered else {},
        "unmet": {} if filtered or accepted else rejected,
        "y_w_step_mm": KNEE_BEM_STEP,
        "rrd_error_loaded_bound_pct": bound,
    }
    summary["knee_goals"] = knee_summary["goals"]
    summary["knee_rrd_error_loaded_bem_pct"] = knee_summary["loaded_bem"]["rrd_error_pct_loaded"]
    return replace(run, table=table, knee=knee, summary=summary, knee_report=knee_report)


def write_pareto(run: ParetoRun, lp: LoadedProblem, folder: Path, progress=print) -> ParetoRun:
    """pareto.csv, profiles/, resolved.yaml, summary.json, the front figures and the knee design's report (the
    knee confirmed by the BEM first, :func:`confirm_knee`); returns the run as written."""
    from rpo import plotting
    from rpo.rundir import versions, write_json

    run = confirm_knee(run, lp, progress, workers=int(run.summary.get("workers") or 1), folder=folder)
    run.table.to_csv(folder / "pareto.csv", index=False, float_format="%.6g")
    (folder / "profiles").mkdir()
    for pid, sides in run.profiles.items():
        for side, df in sides.items():
            df.to_csv(folder / "profiles" / f"{pid}_{side}.csv", index=False, float_format="%.9g")
    (folder / "resolved.yaml").write_text(lp.resolved_yaml())
    nd = run.front.nondominated()
    knee = run.front.ids.index(run.knee) if run.knee else None
    # constant objectives show nothing: left out; maximised ones shown in their own sense
    spec = with_fleet(FRONT, run.table)
    shown = [k for k, (c, _, _) in enumerate(spec) if c not in run.summary["constant_objectives"]]
    F = run.front.F[:, shown] * np.array([spec[k][1] for k in shown])
    names = [spec[k][2] for k in shown]
    # parallel coordinates scale 0 = best: a maximised objective enters negated
    F_min = run.front.F[:, shown]
    names_min = [n if spec[k][1] > 0 else f"−{n}" for k, n in zip(shown, names, strict=True)]
    plotting.save(
        plotting.pareto_projections(F, names, nd, knee, f"{lp.problem.name}: verified front"),
        folder / "pareto_front.png",
    )
    plotting.save(
        plotting.pareto_parallel(F_min, names_min, nd, knee, f"{lp.problem.name}: parallel coordinates"),
        folder / "pareto_parallel.png",
    )
    if run.knee_report is not None:
        progress(f"  knee design {run.knee}: full report in knee/")
    write_json(folder / "summary.json", {**run.summary, "versions": versions()})
    return run
