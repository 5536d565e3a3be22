"""``rpo pareto``: a front of grinding designs, every point verified independently.

Goal constraints (``optimize.pareto.goal_constraints``, default on): every
point of the sweep is an NLP with the problem's goals as ε-constraints — the
RRD error ``f_rrd`` at most a share of the budget the load compensation leaves
below ``goals.rrd_error_pct`` (:func:`goal_epsilon`), the conicity inside
``goals.conicity_3mm`` (``f_conicity`` ~ 0) — so that the sweep trades what may
be traded (contact stress, metal removed, RRD error within its goal) and the
knee is chosen among usable designs. Without them the weighted sum trades the
RRD error itself away (docs/optimization.md §7: 46-51 % on the removal extreme).

Sweep (:mod:`rpo.optimize.pareto_set`): a weighted sum over the simplex of the
(f_rrd, f_stress, f_removal) weights (goal-constrained; (f_rrd, f_conicity,
f_stress) without the goal constraints) with ``optimize.pareto.divisions``,
then an ε-constraint sweep on f_stress and on f_removal between the values the
weighted-sum points reached (``optimize.pareto.epsilon_points`` each), which
reaches non-convex parts of the front a weighted sum cannot. Neighbouring
points form chains; each chain's NLP solves run in one worker (a local process,
or a Dask worker when ``--scheduler`` is given), which builds its own NLP once
and warm starts every point from the previous one. The verification of each
solved point is a task of its own, which any free worker takes (the chains
first: they are the sweep's critical path), so no worker waits for the longest
chain while points are left to verify (:func:`_pipeline`).

Design ranges (``optimize.pareto.design_ranges`` or ``rpo pareto --design-ranges``): the traverse
``|y_w| <= Y`` over which the design follows the requirement is a decision too, from a tread-only range to the
problem's own; so is the load compensation's factor (``optimize.pareto.load_factors``, ``--load-factors``).
Each case (range, factor) is its own NLP (:func:`rpo.problem.design_range.at_case`: the same requirement, point
for point), with its own simplex and ε chains; its start design (the problem's targets there, what ``rpo design``
makes) is verified as a point of the front too (:class:`StartDesign`).
The console output of every task goes to the run's ``pareto.log`` (:mod:`rpo.problem.sweep_log`).

Every point's optimum is designed and verified like ``rpo design`` does
(forward contact on the spliced rails, RRD error, EN 15302 Klingel conicity),
plus the Kik-Piotrowski p_max along the sweep and the BEM p_max at the
position of the largest KP pressure of each rail, at the problem's load.
Points where the NLP and the verification disagree beyond the stated
tolerances are flagged (``disagrees``).
"""

from __future__ import annotations

import os
import time
from contextlib import nullcontext
from dataclasses import dataclass, replace
from functools import cache
from pathlib import Path

import numpy as np
import pandas as pd

from rpo.errors import RpoError, SolveError
from rpo.optimize.nlp import DesignNLP, NLPResult, NLPSettings, WarmStart
from rpo.optimize.pareto_set import (
    SweepPoint,
    chains,
    coarse_to_fine,
    epsilon_points,
    nondominated,
    weight_simplex,
)
from rpo.problem.design_range import at_case, case_prefix, design_cases
from rpo.problem.front import OBJECTIVES, SKIPPED, STRESS_GOAL_PCT, ParetoRun, check_goals, summarise, write_pareto
from rpo.problem.loader import LoadedProblem, load_problem
from rpo.problem.peak_pressure import PeakPressure, peak_pressure
from rpo.problem.population_run import population_columns
from rpo.problem.sweep_log import LOG_ENV, into_log
from rpo.problem.workers import ClusterLost, DaskCluster, InProcess, LocalProcesses, tick

__all__ = [
    "sweep_points",
    "epsilon_chains",
    "run_pareto",
    "run_pareto_command",
    "verify_optimum",
    "front_settings",
    "goal_epsilon",
    "with_sweep_settings",
    "start_designs",
    "range_chains",
    "CONICITY_EPSILON",
]

#: goal constraint on f_conicity (mean distance of the harmonic conicity at 1-3 mm from the goal window) [-]:
#: the smooth max(·, 0) of the term is 5e-5 at the window's edge, so 1e-4 allows 7.5e-5 outside it, ~0
CONICITY_EPSILON = 1e-4
#: resolution of the NLP terms when the weighted sum's own front is sorted out (ε ranges): differences below
#: it (e.g. f_rrd 3e-7 against 2e-6 %, IDAS and Ipopt tolerance) do not make a point non-dominated
TERM_RESOLUTION = {"f_rrd": 1e-3, "f_conicity": 1e-5, "f_stress": 1e-3, "f_removal": 1e-2}
#: multiplier of the removal weight in the goal-constrained simplex: f_removal is the spliced rails' area (20-110
#: mm² on the flagship, scaled by 10 mm² in the NLP), f_stress and f_rrd are of order 0.3-1 after their scales, so
#: at unit weight the removal would drown the other two everywhere but on the simplex's edge without it
REMOVAL_WEIGHT = 0.1
#: status (prefix) of a point whose NLP ended infeasible (:func:`solve_chain`)
INFEASIBLE = "infeasible"
#: how often the parent looks for finished points while the workers run [s]
PROGRESS_POLL_S = 0.5

_WORKER: dict[str, object] = {}


def goal_epsilon(lp: LoadedProblem, design_rrd_error_pct: float) -> dict[str, float]:
    """The ε bounds that make every point of the sweep meet the problem's RRD and conicity goals.

    ``f_rrd`` (ΔR* against the requirement) may use ``optimize.pareto.rrd_share`` of the budget that
    ``goals.rrd_error_pct`` leaves once the problem's own design is verified: the verified error is that of
    the traced ΔR*, which the load compensation moves off the requirement (``design_rrd_error_pct``, the
    problem's own design's verified error, ~0.7 % of the flagship's 1 %); Eq. 13 is an L1 norm, so the
    verified error is at most ``f_rrd`` plus the compensation's share — which varies from design to design,
    hence the share < 1. ``f_conicity`` at most :data:`CONICITY_EPSILON` (inside the window). (A bound on
    ``f_conformity`` for ``goals.no_conformal_patch`` was tried: it does not separate the designs the
    verification finds conformal and left 8 of 27 flagship points infeasible; docs/optimization.md §7.)

    Parameters
    ----------
    design_rrd_error_pct : float
        Verified RRD error of the problem's own design against its requirement [%].
    """
    cfg = lp.problem.optimize.pareto
    budget = lp.problem.goals.rrd_error_pct - design_rrd_error_pct
    # a start on the requirement (f_rrd = 0) stays feasible even when the compensation spends the whole budget
    return {"f_rrd": max(cfg.rrd_share * budget, 1e-3), "f_conicity": CONICITY_EPSILON}


def sweep_points(lp: LoadedProblem, goal: dict[str, float] | None = None) -> list[SweepPoint]:
    """The weighted-sum points of the problem (the ε points follow from their results), snake-ordered.

    With ``goal`` (the ε bounds of :func:`goal_epsilon`) the simplex is over the terms a goal-meeting design
    may trade, (f_rrd, f_stress, f_removal) at unit multipliers (f_conicity is ~0 inside its window, so its
    weight would not move a point; f_removal's weight times :data:`REMOVAL_WEIGHT`); without, over (f_rrd,
    f_conicity, f_stress) with f_rrd and f_conicity ×10.

    With several cases (:func:`design_cases`: design ranges, load factors) the simplex is repeated for each,
    widest range first, the ids prefixed by the case (:func:`case_prefix`, e.g. ``y8w03``, ``y10c0.3w01``).
    """
    base = lp.problem.optimize.weights.model_dump()
    divisions = lp.problem.optimize.pareto.divisions
    cases = design_cases(lp)
    pts: list[SweepPoint] = []
    if divisions == 0:  # the start designs only (:func:`start_designs`)
        return pts
    for y_end, factor in cases:
        prefix = case_prefix(y_end, factor, len(cases) > 1)
        if goal is None:
            for k, w in enumerate(weight_simplex(("f_rrd", "f_conicity", "f_stress"), divisions)):
                weights = {
                    **base,
                    "f_rrd": 10 * w["f_rrd"],
                    "f_conicity": 10 * w["f_conicity"],
                    "f_stress": w["f_stress"],
                }
                pts.append(SweepPoint(f"{prefix}w{k:02d}", weights, {}, "weighted", y_end, factor))
            continue
        for k, w in enumerate(weight_simplex(("f_rrd", "f_stress", "f_removal"), divisions)):
            w = {**w, "f_removal": REMOVAL_WEIGHT * w["f_removal"]}
            pts.append(SweepPoint(f"{prefix}w{k:02d}", {**base, **w}, dict(goal), "weighted", y_end, factor))
    return pts


@dataclass(frozen=True)
class StartDesign:
    """The problem's own targets at one design range, as the sweep verifies an optimum (no NLP solve).

    The start of that range's NLP and the design ``rpo design`` makes there: on a narrow range the light
    regrind itself (the flagship at ±8 mm: 0.35 mm deepest cut), which the weighted sum need not come back to.
    """

    rrd: object
    band: object
    roll0: float
    status: str = "start design (the problem's targets, not optimised)"
    iterations: int = 0
    wall_time_s: float = 0.0

    @property
    def terms(self) -> dict[str, float]:
        return {k: np.nan for k in (*OBJECTIVES, "f_conformity")}

    @property
    def values(self) -> dict[str, float]:
        return {}


def start_designs(lp: LoadedProblem, original) -> tuple[tuple[SweepPoint, StartDesign], ...]:
    """One :class:`StartDesign` per case (:func:`design_cases`) when there are several (ids ``y<range>s``,
    ``y<range>c<factor>s``), else none."""
    from rpo.problem.run import targets

    cases = design_cases(lp)
    if len(cases) < 2:
        return ()
    out = []
    for y_end, factor in cases:
        pr = at_case(lp, y_end, factor).problem
        rrd, band = targets(pr, original)
        point = SweepPoint(f"{case_prefix(y_end, factor, True)}s", {}, {}, "start", y_end, factor)
        out.append((point, StartDesign(rrd, band, pr.design.roll0)))
    return tuple(out)


def range_chains(points: list[SweepPoint], n: int) -> list[list[SweepPoint]]:
    """The points in contiguous chains for warm starts, never across design ranges (different NLPs).

    ``n`` chains in all when there is one range; else each range's points are ``max(1, n // ranges)`` chains.
    """
    by_range: dict[float | None, list[SweepPoint]] = {}
    for p in points:
        by_range.setdefault((p.design_range, p.load_factor), []).append(p)
    per = max(1, n // len(by_range)) if by_range else 1
    return [c for pts in by_range.values() for c in chains(pts, per) if c]


def _problem_of(
    source: str | LoadedProblem, design_range: float | None = None, load_factor: float | None = None
) -> LoadedProblem:
    """The problem (a YAML path, or a loaded problem, e.g. with ``rpo pareto``'s overrides) at one case: narrowed
    to ``design_range`` [mm] with the load compensation's ``load_factor`` (:func:`at_case`), loaded once per
    process."""
    key = source if isinstance(source, str) else (str(source.path), source.problem.model_dump_json())
    if _WORKER.get("key") != key:
        lp0 = load_problem(source) if isinstance(source, str) else source
        _WORKER.update(key=key, lp=lp0, ranges={}, nlps={})
    lp: LoadedProblem = _WORKER["lp"]  # type: ignore[assignment]
    if design_range is None and load_factor is None:
        return lp
    ranges: dict = _WORKER["ranges"]  # type: ignore[assignment]
    case = (design_range, load_factor)
    if case not in ranges:
        ranges[case] = at_case(lp, design_range, load_factor)
    return ranges[case]


def _nlp_of(
    path: str | LoadedProblem, design_range: float | None = None, load_factor: float | None = None
) -> tuple[LoadedProblem, DesignNLP]:
    """The problem (at the case ``design_range``, ``load_factor``) and its NLP, built once per process and case."""
    lp = _problem_of(path, design_range, load_factor)
    nlps: dict = _WORKER["nlps"]  # type: ignore[assignment]
    comp = lp.problem.design.load_compensation
    key = (lp.problem.design.y_end, None if comp is None else comp.factor)
    if key not in nlps:
        from rpo.problem.optimize import problem_nlp

        nlps[key] = problem_nlp(lp, front_settings(lp)).nlp
    return lp, nlps[key]


def front_settings(lp: LoadedProblem) -> NLPSettings:
    """The NLP settings of the front's points: the problem's, with the sweep's iteration limit and the terms that
    follow the verified objectives the front is judged by (``NLPSettings.front_terms``, docs/pareto.md §2)."""
    from rpo.problem.optimize import settings_of

    return settings_of(lp, max_iter=lp.problem.optimize.pareto.max_iter, front_terms=True)


def verify_optimum(lp: LoadedProblem, result: NLPResult, worn: PeakPressure | None = None) -> dict:
    """Design and verify one optimum (rpo design's chain, KP over the range, BEM where the peak can be).

    ``worn`` is the original (worn) rails' :func:`peak_pressure` at the verification load, the reference of the
    stress goal (``None``: the two figures it gives are left to :func:`stress_goal`).
    """
    from rpo.problem.run import solve

    pr = lp.problem
    run = solve(lp, progress=lambda *_: None, chosen=(result.rrd, result.band, result.roll0))
    s = run.summary
    table = run.verification.table
    peak = peak_pressure(table, pr.verify.load, pr.design.y_end)
    p_kp, p_bem = peak.kp, peak.bem
    profiles = {}
    area = 0.0
    for side, sr in run.design.rails.items():
        removal = np.interp(sr.profile.y, sr.y, sr.removal, left=0.0, right=0.0)
        profiles[side] = pd.DataFrame({"y": sr.profile.y, "z": sr.profile.z, "removal": removal})
        # the removal is a normal depth: along the surface, ds = sqrt(1 + z'^2) dy (the gauge face is steep)
        ds = np.sqrt(1.0 + sr.profile.slope(sr.y) ** 2)
        area += float(np.trapezoid(np.clip(sr.removal, 0.0, None) * ds, sr.y))
    load_key = f"{float(pr.verify.load):g}"
    return {
        # against the problem's required RRD (the design summary's figure), and against the design's own traced
        # ΔR* (the verification's f1: the forward check of the DAE, ~0 unless they disagree)
        "verified_rrd_error_pct": s["rrd_error_pct"],
        "verified_rrd_error_design_pct": run.verification.f1,
        # the loaded contact at the service load (Kik-Piotrowski; the knee is checked by the BEM too)
        "verified_rrd_error_loaded_pct": s["rrd_error_pct_loaded"][load_key],
        "verified_conicity_3mm": s["conicity_3mm"],
        "conicity_distance": abs(s["conicity_3mm"] - pr.target.rrd.conicity),
        "verified_p_max_mpa": p_bem,
        "verified_p_max_kp_mpa": p_kp,
        "verified_p_max_fine_mpa": peak.bem_fine,
        "verified_p_max_at_y_w": peak.bem_at[1],
        "verified_p_max_side": peak.bem_at[0],
        # removed cross-section of both rails over the traced region (the design's own removal) [mm²]
        "removal_area_mm2": area,
        "max_removal_mm": s["max_removal_mm"],
        "min_removal_mm": s["min_removal_mm"],
        "goals_met": all(g["met"] for g in s["goals"].values()),
        "goals_unmet": " ".join(k for k, g in s["goals"].items() if not g["met"]),
        # the wheels: fleet on the designed rails (NaN without one; docs/population.md)
        **population_columns(lp, run),
        "profiles": profiles,
        "chosen": (result.rrd, result.band, result.roll0),
    } | (stress_goal(p_bem, peak.bem_fine, worn) if worn is not None else {})


def stress_goal(p_bem: float, p_bem_fine: float, worn: PeakPressure) -> dict:
    """``p_max_below_worn_pct`` and ``p_max_goal_met`` of a design's BEM p_max (both cell sizes) [MPa].

    The stress goal: the BEM p_max :data:`STRESS_GOAL_PCT` below the worn rail's, on both cell sizes (a rail
    corner's value grows as the cells shrink).
    """
    return {
        "p_max_below_worn_pct": 100.0 * (1.0 - p_bem / worn.bem),
        "p_max_goal_met": bool(max(p_bem, p_bem_fine) <= (1.0 - STRESS_GOAL_PCT / 100.0) * worn.bem),
    }


def _row(point: SweepPoint, res: NLPResult | None, ver: dict | None, error: str = "") -> dict:
    w, e = point.weights, point.epsilon
    row = {
        "id": point.id,
        "kind": point.kind,
        "design_range_mm": np.nan if point.design_range is None else point.design_range,
        # None: the problem's own factor (filled in by rpo.problem.front.summarise)
        "load_compensation_factor": point.load_factor,
        "w_rrd": w.get("f_rrd", 0.0),
        "w_conicity": w.get("f_conicity", 0.0),
        "w_stress": w.get("f_stress", 0.0),
        "w_removal": w.get("f_removal", 0.0),
        "eps_rrd": e.get("f_rrd", np.nan),
        "eps_conicity": e.get("f_conicity", np.nan),
        "eps_stress": e.get("f_stress", np.nan),
        "eps_removal": e.get("f_removal", np.nan),
    }
    if res is not None:
        row.update({k: res.terms[k] for k in (*OBJECTIVES, "f_conformity")})
        row.update(status=res.status, iterations=res.iterations, wall_time_s=res.wall_time_s)
        row.update({f"x.{k}": v for k, v in res.values.items()})
    else:
        row.update({k: np.nan for k in (*OBJECTIVES, "f_conformity")})
        row.update(status=f"failed: {error}", iterations=0, wall_time_s=np.nan)
    if ver is not None:
        row.update({k: v for k, v in ver.items() if k not in ("profiles", "chosen")})
        row["chosen"] = ver["chosen"]
    return row


def solve_chain(
    path: str, chain: list[SweepPoint], warm: WarmStart | None = None
) -> list[tuple[dict, NLPResult | None]]:
    """The NLP of every point of one chain in order, each warm-started from the previous feasible optimum.

    ``warm`` starts the first point (e.g. the weighted-sum optimum nearest to an ε chain's first level). Returns
    ``(row, result)`` per point; ``result`` (to verify, :func:`verify_point`) is ``None`` where the point failed,
    ended infeasible or was skipped. One :func:`rpo.problem.workers.tick` per point.

    An ε chain bounds one term ever tighter with the same weights (:func:`epsilon_chains`), so two kinds of
    level are recorded as skipped, not solved: those tighter than a level that ended infeasible (they would
    start from the same warm start, a failed point leaves it, towards a subset of the set it did not reach; on
    the flagship such levels took 20-27 s each and ended infeasible too), and a level that the previous level's
    optimum already meets (its bound is inactive there, so that optimum is a KKT point of this NLP too; on the
    flagship Ipopt spent 20 iterations from it and came back to it, a duplicate design).
    """
    with into_log(f"NLP chain {' '.join(p.id for p in chain)}"):
        return _solve_chain(path, chain, warm)


def _solve_chain(path: str, chain: list[SweepPoint], warm: WarmStart | None) -> list[tuple[dict, NLPResult | None]]:
    _, nlp = _nlp_of(path, *((chain[0].design_range, chain[0].load_factor) if chain else (None, None)))
    out: list[tuple[dict, NLPResult | None]] = []
    unreached = None  # the first ε level of this chain that ended infeasible
    previous: tuple[SweepPoint, NLPResult] | None = None  # the last solved ε level of this chain
    for point in chain:
        why = ""
        if point.kind == "epsilon" and unreached is not None:
            why = f"tighter than {unreached}, which ended infeasible from the same start"
        elif point.kind == "epsilon" and previous is not None and _same_nlp_met(previous, point):
            why = f"the optimum of {previous[0].id} meets this level: its bound is inactive there"
        if why:
            row = _row(point, None, None)
            row["status"] = f"{SKIPPED} ({why})"
            out.append((row, None))
        else:
            out.append(_solve_point(nlp, point, warm))
            if point.kind == "epsilon" and out[-1][0]["status"].startswith(INFEASIBLE):
                unreached = point.id
            res = out[-1][1]
            previous = (point, res) if res is not None and point.kind == "epsilon" else previous
        if out[-1][1] is not None:  # a failed point leaves the next one the previous warm start
            warm = out[-1][1].warm_start
        tick(1)
    return out


def _same_nlp_met(previous: tuple[SweepPoint, NLPResult], point: SweepPoint) -> bool:
    """``point`` has the weights of the solved ``previous`` point, whose optimum meets all its ε bounds."""
    done, res = previous
    return done.weights == point.weights and all(res.terms[n] <= bound for n, bound in point.epsilon.items())


def _solve_point(nlp: DesignNLP, point: SweepPoint, warm: WarmStart | None) -> tuple[dict, NLPResult | None]:
    """Ipopt on one point (warm-started where a neighbour gives the start); failures recorded in the row."""
    try:
        res = nlp.solve(point.weights, point.epsilon, warm=warm, trust_region=warm is None)
    except Exception as e:  # noqa: BLE001 - one point's failure (any stage) is recorded, the sweep goes on
        return _failed(point, e), None
    if res.max_violation > 1e-4:
        row = _row(point, res, None)
        row["status"] = f"{INFEASIBLE} ({res.status}, violation {res.max_violation:.2g})"
        return row, None
    return _row(point, res, None), res


def _failed(point: SweepPoint, e: Exception) -> dict:
    kind = "" if isinstance(e, RpoError) else f"{type(e).__name__}: "
    return _row(point, None, None, kind + str(e).splitlines()[0][:120])


def verify_point(
    path: str, point: SweepPoint, res: NLPResult, worn: PeakPressure | None = None
) -> tuple[dict, dict[str, pd.DataFrame] | None]:
    """The independent verification of one point's optimum (:func:`verify_optimum`): its full row and profiles.

    A verification that fails makes the point failed, as before its NLP terms were known (``(row, None)``).
    """
    lp = _problem_of(path, point.design_range, point.load_factor)
    t0 = time.perf_counter()
    try:
        with into_log(f"verification {point.id}"):
            ver = verify_optimum(lp, res, worn)
    except Exception as e:  # noqa: BLE001 - recorded as the point's status
        return _failed(point, e), None
    row = _row(point, res, ver)
    row["verify_time_s"] = time.perf_counter() - t0
    return row, ver["profiles"]


#: priorities of the sweep's tasks: a chain's NLP solves are sequential (the longest chain is the sweep's critical
#: path), verifications are independent and fill the workers' idle time
CHAIN_PRIORITY, VERIFY_PRIORITY = 1, 0


def _pipeline(
    executor,
    path: str,
    weighted: list[list[SweepPoint]],
    epsilon_of,
    worn_of,
    progress,
    total: int,
    starts: tuple = (),
) -> tuple[list[tuple[dict, dict | None]], float]:
    """Run the weighted chains, then the ε chains, and verify every solved point, as the workers come free.

    ``epsilon_of(results)`` gives the ε chains and their warm starts from the weighted chains' ``(row, result)``
    (all of them: the levels span their front); ``worn_of()`` the worn rails' :class:`PeakPressure` (cached:
    found by the parent once the first tasks run; the verifications do not wait for it, the parent sets the
    stress goal of their rows afterwards, :func:`stress_goal`). A free worker takes a start design's
    verification first, then a ready chain before a ready NLP point's verification. ``progress(n, total)``:
    ``total`` steps, one per solved and one per verified point (a point that is not verified counts both at
    once). Returns the ``(row, profiles)`` of every point and the time [s] at which the last weighted chain ended.
    """
    # the table's order: the start designs, the weighted chains', then the ε chains' points (the rows arrive as
    # the tasks end). The start designs are verified first, in bisection order over the ranges (coarse_to_fine):
    # a few verifications give a front that spans the decision, while the first NLP optimum of a chain needs a
    # minute or more (flagship, 3 ranges: the first verified point at 122 s when the chains went first)
    ready: list[tuple] = [("verify", *starts[k]) for k in coarse_to_fine(len(starts))]
    ready += [("chain", g, None, "weighted") for g in weighted]
    order = {p.id: k for k, p in enumerate([*(p for p, _ in starts), *(p for g in weighted for p in g)])}
    running: dict = {}
    done_rows: list[tuple[dict, dict | None]] = []
    weighted_results: list[tuple[dict, NLPResult | None]] = []
    left, told, solved = len(weighted), 0, 0
    t0, t_weighted = time.perf_counter(), 0.0
    progress(0, total)
    try:  # a lost cluster takes the points finished so far with it, to be kept
        while ready or running:
            while ready and (executor.capacity is None or len(running) < executor.capacity):
                # the start designs, then chains (ready keeps them ahead of the NLP points' verifications)
                task = ready.pop(0)
                if task[0] == "chain":
                    fut = executor.submit(solve_chain, path, task[1], task[2], priority=CHAIN_PRIORITY)
                else:
                    # the worn rails' peak is not waited for: the parent sets the stress goal (stress_goal)
                    fut = executor.submit(verify_point, path, task[1], task[2], None, priority=VERIFY_PRIORITY)
                running[fut] = task
            worn_of()  # found by the parent while the workers run (cached)
            done = executor.wait(running, PROGRESS_POLL_S)
            told += executor.drain(progress, total)
            for fut in done:
                task = running.pop(fut)
                if task[0] == "verify":
                    done_rows.append(fut.result())
                    done_rows[-1][0]["finished_s"] = time.perf_counter() - t0
                    progress(1, total)
                    continue
                results = fut.result()
                solved += len(results)
                if not executor.ticks:
                    progress(len(results), total)
                unverified = [(row, None) for row, res in results if res is None]
                for row, _ in unverified:
                    row["finished_s"] = time.perf_counter() - t0
                done_rows += unverified
                if unverified:
                    progress(len(unverified), total)
                points = {p.id: p for p in task[1]}
                ready += [("verify", points[row["id"]], res) for row, res in results if res is not None]
                if task[3] == "weighted":
                    weighted_results += results
                    left -= 1
                    if left == 0:
                        t_weighted = time.perf_counter() - t0
                        groups, starts = epsilon_of(weighted_results)
                        chains_now = [("chain", g, w, "epsilon") for g, w in zip(groups, starts, strict=True)]
                        order.update({p.id: len(order) + k for k, p in enumerate(p for g in groups for p in g)})
                        ready = chains_now + ready
    except ClusterLost as e:
        e.rows = sorted(done_rows, key=lambda rp: order[rp[0]["id"]])
        n_points = (total - len(starts)) // 2 + len(starts)  # an NLP point is two steps (solve, verify), a start one
        e.tell(f"the Dask scheduler at {e.address} went away after {len(done_rows)} of {n_points} points")
        raise
    if executor.ticks:
        executor.drain(progress, total, until=solved - told, timeout=PROGRESS_POLL_S)
    done_rows.sort(key=lambda rp: order[rp[0]["id"]])
    return done_rows, t_weighted


def run_pareto(lp: LoadedProblem, workers: int | None = None, scheduler: str | None = None, progress=None) -> ParetoRun:
    """Run the whole sweep (weighted sum, then ε-constraint, every point verified) and build the verified front.

    Parameters
    ----------
    workers : int, optional
        Local worker processes (default ``optimize.pareto.workers``).
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://host:port``); the tasks then run there.
    progress : callable, optional
        ``progress(done_now, total)`` as the steps finish (``done_now = 0`` when the sweep of ``total`` steps
        starts: one NLP solve and one verification per point; on a Dask cluster a chain's solves count when it
        ends).
    """
    t0 = time.perf_counter()
    cfg = lp.problem.optimize.pareto
    workers = cfg.workers if workers is None else workers
    progress = progress or (lambda *_: None)
    # the loaded problem itself travels to the workers: overrides of the command line hold there too
    path = replace(lp, path=Path(lp.path).resolve())
    n_chains = max(workers, 1)
    if scheduler:
        executor = DaskCluster(scheduler)
    elif workers > 1:
        executor = LocalProcesses(workers)
    else:
        executor = None
    with executor if executor is not None else nullcontext():
        if isinstance(executor, LocalProcesses):
            # the NLP only where NLP points are solved: a front of start designs needs none, and the workers would
            # build it (10-20 s) before their first verification
            executor.prebuild(_nlp_of if cfg.divisions else _problem_of, path)
        with into_log("the problem's own design"):
            goal, own, original = _own_design(lp)
        t_own = time.perf_counter() - t0
        points = sweep_points(lp, goal)
        # ε chains start from weighted optima: none without weighted points
        n_eps = 2 * cfg.epsilon_points * len(design_cases(lp)) if cfg.divisions else 0
        starts = start_designs(lp, original)
        total = 2 * (len(points) + n_eps) + len(starts)
        # the reference of every point's stress goal, found once (the verifications receive it)
        worn_of = cache(lambda: peak_pressure(original, lp.problem.verify.load, lp.problem.design.y_end))

        def epsilon_of(results):
            return epsilon_chains(lp, results, n_chains, goal)

        run_on = executor if executor is not None else InProcess(progress, total)
        rows, t_weighted = _pipeline(
            run_on, path, range_chains(points, n_chains), epsilon_of, worn_of, progress, total, starts
        )
        worn = worn_of()
    for row, _ in rows:
        if np.isfinite(row.get("verified_p_max_mpa", np.nan)):
            row.update(stress_goal(row["verified_p_max_mpa"], row["verified_p_max_fine_mpa"], worn))
    wall = time.perf_counter() - t0
    times = {
        "wall": wall,
        "own_design": t_own,
        "weighted_chains": t_weighted,
        "after_weighted_chains": wall - t_own - t_weighted,
    }
    run = summarise(lp, rows, goal, own, worn, times, workers, scheduler)
    if lp.problem.verify.dynamics:  # the non-dominated points through the dynamics block (docs/dynamics.md)
        from rpo.problem.dynamics_verify import pareto_dynamics

        nd = [i for i, k in zip(run.front.ids, run.front.nondominated(), strict=True) if k]
        run.summary["dynamics"] = pareto_dynamics(lp, run.profiles, nd, None)  # the dynamics block's workers
    return run


def _own_design(lp: LoadedProblem):
    """The goal bounds from the problem's own design (:func:`goal_epsilon`), its verified error, the worn table.

    How much of the RRD-error budget its load compensation spends; if it cannot be designed, the whole budget
    is taken (the verification still decides every goal). Without goal constraints or without NLP points
    (``divisions: 0``, a front of start designs, the problem's own among them): ``(None, None, table)``.
    """
    from rpo.contact.sweep import contact_sweep
    from rpo.problem.run import solve

    goal = None
    # the goal bounds are for NLP points; a front of start designs verifies the problem's own design as one of them
    if lp.problem.optimize.pareto.goal_constraints and lp.problem.optimize.pareto.divisions:
        try:
            own_run = solve(lp, progress=lambda *_: None, loaded=False)
            own = own_run.summary["rrd_error_pct"]
            return goal_epsilon(lp, own), own, own_run.original
        except SolveError:
            goal = goal_epsilon(lp, 0.0)
    return goal, None, contact_sweep(lp.pair(), lp.sweep())


def epsilon_chains(
    lp: LoadedProblem, results: list, n_chains: int, goal: dict[str, float] | None = None
) -> tuple[list[list[SweepPoint]], list[WarmStart | None]]:
    """ε-constraint chains on f_stress and on f_removal, with the warm start of each chain.

    ``results``: the weighted chains' ``(row, NLPResult or None)`` (:func:`solve_chain`). The levels lie strictly
    between the smallest and largest value of the term on the weighted sum's own front: the feasible weighted
    points that no other dominates in the NLP terms the sweep trades (with
    ``goal``: f_rrd, f_stress, f_removal; without: all four) — the payoff range of the ε-constraint method,
    not stretched by a dominated outlier (on the goal-constrained flagship one weighted point removed 47 mm²
    where the front spans 2.6-6.7 mm²). Each term's levels form ``n_chains`` contiguous chains (the workers
    share them as they come free); each chain runs from its loosest level to its tightest (small steps, each
    point warm-started from the previous) and starts from the weighted-sum optimum nearest to its first level
    among those meeting it. (Running from the tightest level, started at the weighted optimum meeting
    every level, left more points infeasible after the iteration limit: on the flagship 10 of 12 against 4
    of 12.) The bounded term's weight is 0; with ``goal`` (:func:`goal_epsilon`, bounding every point too) the
    other traded terms weigh 1, as at the centre of the simplex's opposite edge, else the problem's weights.

    With several cases (design ranges, load factors) each case's levels span that case's own weighted front,
    its chains start from its own optima (``n_chains // cases`` chains per term and case).
    """
    cases = design_cases(lp)
    groups: list[list[SweepPoint]] = []
    starts: list[WarmStart | None] = []
    for y_end, factor in cases:
        mine = [
            (r, res)
            for r, res in results
            if len(cases) == 1 or (r.get("design_range_mm"), r.get("load_compensation_factor")) == (y_end, factor)
        ]
        prefix = case_prefix(y_end, factor, len(cases) > 1)
        g, w = _range_epsilon_chains(lp, mine, max(n_chains // len(cases), 1), goal, (y_end, factor), prefix)
        groups += g
        starts += w
    return groups, starts


def _range_epsilon_chains(
    lp: LoadedProblem, results: list, per_term: int, goal, case: tuple[float, float | None], prefix: str
):
    """The ε chains of one case, ``(design range, load factor)`` (:func:`epsilon_chains`)."""
    cfg = lp.problem.optimize.pareto
    ok = [(r, res.warm_start) for r, res in results if res is not None and np.isfinite(r.get("f_rrd", np.nan))]
    groups, starts = [], []
    if len(ok) < 2 or not cfg.epsilon_points:
        return groups, starts
    traded = ("f_rrd", "f_stress", "f_removal") if goal else OBJECTIVES
    terms = np.array([[r[t] / TERM_RESOLUTION[t] for t in traded] for r, _ in ok])
    ok = [ok[i] for i in np.flatnonzero(nondominated(np.round(terms)))]
    # n_chains chains per term: the stress chains (submitted first) take more iterations than the removal ones
    # (flagship: 107 against 37), and with one chain per term one worker waited for the other half the stage
    base = lp.problem.optimize.weights.model_dump()
    if goal:
        base.update({t: 1.0 for t in traded}, f_removal=REMOVAL_WEIGHT)
    for name in ("f_stress", "f_removal"):
        vals = np.array([r[name] for r, _ in ok])
        levels = epsilon_points(float(vals.min()), float(vals.max()), cfg.epsilon_points)[::-1]
        w = {**base, name: 0.0}
        pts = [
            SweepPoint(f"{prefix}e{name[2:5]}{k:02d}", w, {**(goal or {}), name: float(v)}, "epsilon", *case)
            for k, v in enumerate(levels)
        ]
        for chain in chains(pts, per_term):
            if not chain:
                continue
            # the weighted optimum nearest to the chain's first (loosest) level among those meeting it
            first = chain[0].epsilon[name]
            cand = np.flatnonzero(vals <= first)
            k = int(cand[np.argmax(vals[cand])]) if cand.size else int(np.argmin(vals))
            groups.append(chain)
            starts.append(ok[k][1])
    return groups, starts


def with_sweep_settings(
    lp: LoadedProblem,
    design_ranges_mm: list[float] | None = None,
    divisions: int | None = None,
    epsilon_points: int | None = None,
    load_factors: list[float] | None = None,
    knee_rrd_error_loaded_pct: float | None = None,
) -> LoadedProblem:
    """``lp`` with the given ``optimize.pareto`` settings replaced (``None`` keeps the problem's).

    Raises
    ------
    ValueError
        A setting outside its field's range (pydantic's message).
    ProblemFileError
        A design range beyond ``design.y_end``; load factors for a problem without ``design.load_compensation``.
    """
    from rpo.problem.schema import ParetoSpec

    cfg = lp.problem.optimize.pareto.model_dump()
    given = {
        "design_ranges": design_ranges_mm,
        "divisions": divisions,
        "epsilon_points": epsilon_points,
        "load_factors": load_factors,
        "knee_rrd_error_loaded_pct": knee_rrd_error_loaded_pct,
    }
    cfg.update({k: v for k, v in given.items() if v is not None})
    spec = ParetoSpec(**cfg)
    opt = lp.problem.optimize.model_copy(update={"pareto": spec})
    out = replace(lp, problem=lp.problem.model_copy(update={"optimize": opt}))
    for y_end, factor in design_cases(out):
        at_case(out, y_end, factor)  # a range beyond the problem's, a factor without compensation: the error now
    return out


def run_pareto_command(
    lp: LoadedProblem, out: Path, workers: int | None, scheduler: str | None, progress=print, bar=None
) -> ParetoRun:
    """Sweep, verify and publish atomically into ``out``; the tasks' console output goes to ``pareto.log``."""
    import shutil
    import tempfile

    from rpo.rundir import run_directory

    with tempfile.TemporaryDirectory(prefix="rpo_pareto_") as scratch:
        log = Path(scratch) / "pareto.log"
        log.touch()
        before = os.environ.get(LOG_ENV)
        os.environ[LOG_ENV] = str(log)  # before the workers start: they inherit it
        try:
            run = run_pareto(lp, workers=workers, scheduler=scheduler, progress=bar)
            check_goals(run)
            with run_directory(out, command="pareto", problem=str(lp.path)) as tmp:
                progress("  writing pareto.csv, profiles and figures ...")
                run = write_pareto(run, lp, tmp, progress)
                shutil.copy(log, tmp / "pareto.log")
        finally:
            if before is None:
                os.environ.pop(LOG_ENV, None)
            else:
                os.environ[LOG_ENV] = before
    return run
