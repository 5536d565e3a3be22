"""The dynamics block of a problem run on its rails: the passages on the worker layer, the verdict, the files.

:func:`solve_dynamics` turns a :class:`~rpo.problem.schema.DynamicsSpec` into the independent tasks of
:mod:`rpo.dynamics.verify` — the contact field of every route on every set of rails at the default
station spacing and at half of it, the critical speed on every set of rails, then the passages of each
route (every rails, seed and spacing, integrated together as one task) — runs them on
:mod:`rpo.problem.workers` (in this process, or on local worker processes) and summarises them.
``rpo design`` (``verify.dynamics``) and ``rpo pareto`` call it with the rails they designed; ``rpo dynamics``
(:mod:`rpo.problem.dynamics`) designs them first.

Outputs of :func:`write_dynamics`: ``dynamics.csv`` (long format: route, rail, seed, spacing, wheelset,
time and the passage's columns), ``dynamics_along_track_<route>.png`` (old vs new, first seed),
``dynamics_spread.png`` (new/old ratios over the seeds and at half the spacing) and
``dynamics_stability.png``.
"""

from __future__ import annotations

import itertools
import shutil
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd

from rpo.contact.pair import WheelRailPair
from rpo.dynamics import figures
from rpo.dynamics.tables import DEFAULT_SPACING
from rpo.dynamics.track import TrackLayout, curve_layout
from rpo.dynamics.turnout import route_layout
from rpo.dynamics.vehicle import vehicle_by_name
from rpo.dynamics.verify import (
    CRITERIA,
    PASSAGE_TICKS,
    RAILS,
    SHARED_METRICS,
    FieldTask,
    Passage,
    PassageResult,
    TrackCase,
    build_field,
    run_critical_speed,
    run_passages,
    summarise,
)
from rpo.errors import ContactError, ProblemFileError, RpoError, SolveError
from rpo.plotting import save
from rpo.problem.loader import LoadedProblem
from rpo.problem.schema import CurveTrackSpec, DynamicsSpec, RunRailsSpec, TurnoutTrackSpec
from rpo.problem.workers import InProcess, LocalProcesses, beside, tick
from rpo.rundir import write_csv
from rpo.track import SIDES

__all__ = [
    "DynamicsRun",
    "dynamics_pairs",
    "route_grid",
    "pareto_dynamics",
    "solve_dynamics",
    "track_case",
    "unmet_verdicts",
    "verdicts",
    "write_dynamics",
]


def track_case(spec: DynamicsSpec, route: str = "through", seed: int | None = None) -> TrackCase:
    """The track of the dynamics block for one route and irregularity seed (m in the YAML, mm inside)."""
    t, irr = spec.track, spec.irregularities
    seed = spec.irregularities.seed_list[0] if seed is None else seed
    if isinstance(t, CurveTrackSpec):
        layout = curve_layout(
            t.radius * 1e3,
            t.cant,
            1500.0,
            t.lead * 1e3,
            t.transition * 1e3,
            t.arc * 1e3,
            t.trail * 1e3,
            irr.level,
            seed,
            t.direction == "left",
            irr.scale,
        )
        return TrackCase(layout, "curve")
    if isinstance(t, TurnoutTrackSpec):
        layout = route_layout(t.length * 1e3, t.toe * 1e3, route, t.side, irr.level, seed, irr.scale)
        return TrackCase(layout, "turnout", t.toe * 1e3, t.side, route)
    layout = TrackLayout.tangent(t.length * 1e3, irr.level, seed, irr.scale)
    return TrackCase(layout, "tangent")


def route_grid(spec: DynamicsSpec, case: TrackCase) -> np.ndarray:
    """The ``y_w`` grid of a route's contact tables [mm]: ``±y_max`` every ``y_step``, reaching ``y_max_blade``
    toward the route's switch blade on a turnout (+ for a blade on the left rail)."""
    lo = hi = int(round(spec.y_max / spec.y_step))
    if case.kind == "turnout" and spec.y_max_blade is not None:
        far = int(round(spec.y_max_blade / spec.y_step))
        lo, hi = (lo, far) if case.blade_side == "left" else (far, hi)
    return np.round(spec.y_step * np.arange(-lo, hi + 1), 10)


def dynamics_pairs(
    lp: LoadedProblem, spec: DynamicsSpec, new: WheelRailPair | None = None, base: Path | None = None
) -> dict[str, WheelRailPair]:
    """``{"old": problem rails, "new": ...}``: the given new rails, or those of ``rails: {run: folder}``.

    ``rails: design`` needs ``new`` (the caller designed them); ``rails: stock`` gives the old rails only.
    """
    old = lp.pair()
    pairs = {"old": old}
    if new is not None:
        pairs["new"] = new
    elif spec.rails == "design":
        raise SolveError("dynamics", "rails: design, but no designed rails were given to the dynamics")
    elif isinstance(spec.rails, RunRailsSpec):
        from rpo.profiles import read_profile

        folder = (base or lp.base) / spec.rails.run
        if not any((folder / f"rail_{s}.csv").exists() for s in SIDES):
            raise ProblemFileError(
                f"{lp.path}: dynamics.rails.run {spec.rails.run!r}: no rail_left.csv or rail_right.csv in {folder}"
            )
        rails = {}
        for s in SIDES:
            f = folder / f"rail_{s}.csv"
            rails[s] = read_profile(f, kind="rail", side=s) if f.exists() else old.rail(s)
        pairs["new"] = old.with_rails(rails["left"], rails["right"], keep_placement=True)
    return pairs


@dataclass(frozen=True)
class DynamicsRun:
    """The passages, critical speeds and summary of a dynamics block."""

    results: tuple[PassageResult, ...]
    critical: tuple[dict, ...]
    summary: dict

    def to_dataframe(self) -> pd.DataFrame:
        """``dynamics.csv``: every passage in long format."""
        return pd.concat([r.to_dataframe() for r in self.results], ignore_index=True)


#: scheduling priority of a passage task (plus its simulated seconds); the design, fields and critical speeds are
#: above and below it
_PASSAGES = 1e3


def _routes(spec: DynamicsSpec) -> list[tuple[str, float]]:
    """(route, speed [km/h]) of every route the block runs (one, ``through``, off a turnout)."""
    if isinstance(spec.track, TurnoutTrackSpec):
        return [(r.name, r.resolved_speed(spec.speed)) for r in spec.track.routes]
    return [("through", spec.speed)]


def _executor(workers: int, total: int, progress):
    """The worker layer: ``workers`` local processes, or this process for 0 or 1 (``progress(n, total)`` is told
    the ticks of its tasks)."""
    if workers <= 1:
        return InProcess(progress, total)
    return LocalProcesses(workers)


def solve_dynamics(
    lp: LoadedProblem,
    spec: DynamicsSpec,
    new: WheelRailPair | None = None,
    progress=print,
    base: Path | None = None,
    workers: int | None = None,
    design: Callable[[LoadedProblem], WheelRailPair] | None = None,
) -> DynamicsRun:
    """Run a dynamics block on the rails of ``lp`` (and ``new``); no files written.

    Every piece is a task on ``workers`` local processes (default the block's ``workers``), started as soon
    as what it needs is there: the contact field of each route on each set of rails, the passages over each
    field (compiled: one task per field; rk45: a route's passages batched), the critical speed on each set of
    rails.  ``design`` (a picklable task ``lp -> new pair``, with ``rails: design`` and no ``new``) designs
    the new rails beside the old rails' fields and passages.  The longest work goes first: the design, the
    fields, the passages by simulated time, the critical speeds last.
    """
    t0 = time.perf_counter()
    designing = new is None and design is not None and spec.rails == "design"
    pairs = {"old": lp.pair()} if designing else dynamics_pairs(lp, spec, new, base)
    rails = list(pairs) + (["new"] if designing else [])
    vehicle = vehicle_by_name(spec.vehicle)
    n = int(round(spec.y_max / spec.y_step))
    y_w = np.round(spec.y_step * np.arange(-n, n + 1), 10)
    seeds = spec.irregularities.seed_list
    turnout = isinstance(spec.track, TurnoutTrackSpec)
    spacing = (spec.track.station_spacing * 1e3 if spec.track.station_spacing else DEFAULT_SPACING) if turnout else None
    half = 0.5 * spacing if spacing is not None and spec.convergence else None
    spacings = (spacing,) + ((half,) if half is not None else ())
    routes = _routes(spec)
    lt = spec.lateral_track
    lateral = None if lt is None else lt.model()
    cases = {r: track_case(spec, r, seeds[0]) for r, _ in routes}
    lo, hi = spec.speed_range
    # the passages in their order (route, spacing, seed, rails), each (route, rails, spacing) and its Passage once
    # its rails are known
    keys = [
        (r, kmh, sp, seed, rail)
        for r, kmh in routes
        for sp in spacings
        for seed in (seeds if sp == spacing else seeds[: spec.convergence_seeds])
        for rail in rails
    ]

    layouts: dict[tuple, TrackCase] = {}  # (route, seed): its track, shared by the rails and spacings

    def passage(k: tuple, pair: WheelRailPair) -> Passage:
        r, kmh, sp, seed, rail = k
        radius = 0.5 * (pair.wheelset.radius_left + pair.wheelset.radius_right)
        vertical = None if spec.vertical_track is None else spec.vertical_track.model(radius)
        if (r, seed) not in layouts:
            layouts[(r, seed)] = track_case(spec, r, seed)
        case = replace(layouts[(r, seed)], spacing=sp)
        return Passage(
            rail, seed, vehicle, spec.model, case, kmh / 3.6e-3, spec.friction, radius, spec.output_step, lateral,
            vertical, spec.integrator,
        )  # fmt: skip

    nw = spec.workers if workers is None else workers
    n_fields = len(routes) * len(rails)
    total = n_fields + len(keys) + (len(rails) if spec.critical_speed else 0) + (1 if designing else 0)
    progress(
        f"  {spec.model} ({vehicle.name}), routes {', '.join(f'{r} {k:g} km/h' for r, k in routes)}, "
        f"{len(seeds)} seeds, rails {', '.join(rails)}: {total} tasks on "
        + (f"{nw} local processes" if nw > 1 else "this process")
        + (", the new rails designed beside the old rails' fields" if designing else "")
    )
    done = [0]
    ticks = [0, PASSAGE_TICKS * len(keys)]  # the passages' progress: ticks told, ticks in all

    def show(what: str) -> None:
        if done[0] == total:  # the last tasks' closing ticks may still be queued
            ticks[0] = ticks[1]
        share = f", passages {100 * ticks[0] // max(ticks[1], 1)} % simulated" if ticks[0] else ""
        sys.stderr.write(f"\r  dynamics: {done[0]}/{total} tasks done ({what}){share}".ljust(78))
        if done[0] == total:
            sys.stderr.write("\n")
        sys.stderr.flush()

    def ticked(n: int, _total: int) -> None:
        ticks[0] = min(ticks[0] + n, ticks[1])
        if done[0] < total:
            show("passages running")

    fields: dict[tuple, object] = {}
    done_passages: dict[int, PassageResult] = {}
    critical: dict[str, dict] = {}
    ready: list[tuple] = []  # (priority, order, fn, args, then, what): the larger priority first
    order = itertools.count()

    def push(priority: float, fn, args: tuple, then, what: str) -> None:
        ready.append((priority, next(order), fn, args, then, what))

    def field_done(route: str, rail: str, pair: WheelRailPair):
        def then(result: dict) -> None:
            for sp, fld in result.items():
                fields[(route, rail, sp)] = fld
            # compiled passages (CVODES) are independent: one task per field, so that each field is compiled
            # once; rk45 passages of a route (both rails, every seed and spacing) are batched when both rails'
            # fields are there (one right-hand-side call steps all of them), in as many tasks per route as there
            # are workers for it (a batch costs about what its hardest passage costs alone; with a vertical track
            # one passage a task)
            mine = [(i, k) for i, k in enumerate(keys) if k[0] == route and k[4] == rail]
            ps = [(i, k, passage(k, pair)) for i, k in mine]
            if ps[0][2].compiled:
                for sp in spacings:
                    group = [(i, (k[0], k[4], k[2]), p) for i, k, p in ps if k[2] == sp]
                    submit_passages(group)
            else:
                rk45_waiting.setdefault(route, []).extend((i, (k[0], k[4], k[2]), p) for i, k, p in ps)
                if len({k[1][1] for k in rk45_waiting[route]}) == len(rails):
                    group = sorted(rk45_waiting.pop(route))
                    parts = len(group) if spec.vertical_track is not None else max(1, -(-nw // len(routes)))
                    for j in range(min(parts, len(group))):
                        submit_passages(group[j::parts])

        return then

    rk45_waiting: dict[str, list] = {}

    def submit_passages(group: list) -> None:
        cost = sum(p.case.layout.length / p.speed for _, _, p in group)
        route = group[0][1][0]

        def then(result: list) -> None:
            done_passages.update(zip([i for i, _, _ in group], result, strict=True))
            done[0] += len(group) - 1  # the caller counts one

        args = (tuple(p for _, _, p in group), tuple(fields[k] for _, k, _ in group), tick)
        push(_PASSAGES + cost, run_passages, args, then, f"passages of the {route} route")

    def rails_ready(rail: str, pair: WheelRailPair) -> None:
        for r, _ in routes:
            task = FieldTask(rail, pair, cases[r], route_grid(spec, cases[r]), vehicle.wheel_load, spacings)
            push(1e6 + len(task.y_w), build_field, (task,), field_done(r, rail, pair),
                 f"contact field of the {r} route, {rail} rails")  # fmt: skip
        if spec.critical_speed:
            args = (rail, pair, vehicle, spec.model, spec.friction, y_w, (lo / 3.6e-3, hi / 3.6e-3))
            push(0.0, run_critical_speed, args, lambda res, rail=rail: critical.__setitem__(rail, res),
                 "critical speed")  # fmt: skip

    if designing:

        def designed(pair: WheelRailPair) -> None:
            pairs["new"] = pair
            rails_ready("new", pair)

        push(1e9, design, (lp,), designed, "design of the new rails")
    for rail, pair in list(pairs.items()):
        rails_ready(rail, pair)
    with _executor(nw, total, ticked) as ex:
        running: dict = {}
        while ready or running:
            ready.sort(key=lambda job: (-job[0], job[1]))
            while ready and (ex.capacity is None or len(running) < ex.capacity):
                _, _, fn, args, then, what = ready.pop(0)
                running[ex.submit(fn, *args)] = (then, what)
            finished = [(f, *running.pop(f)) for f in ex.wait(list(running), 1.0)]
            # the free workers take the next ready field or passages before the finished ones' results are read
            # (a field's takes seconds to unpickle, and its passages are built here); a critical speed waits for
            # them, so that it stays last
            ready.sort(key=lambda job: (-job[0], job[1]))
            while ready and finished and ex.capacity is not None and len(running) < ex.capacity:
                if ready[0][0] < _PASSAGES:
                    break
                _, _, fn, args, then, what = ready.pop(0)
                running[ex.submit(fn, *args)] = (then, what)
            for f, then, what in finished:
                then(_result(f, what))
                done[0] += 1
                show(what)
            ex.drain(ticked, ticks[1])
    results = [done_passages[i] for i in range(len(keys))]  # in the order of the passages
    critical = [critical[rail] for rail in rails if rail in critical]
    summary = summarise(results, critical, vehicle, spec.friction, spacing, half)
    summary["model"] = spec.model
    summary["lateral_track"] = (
        None
        if lt is None
        else {
            "mass_t": lt.mass,
            "stiffness_n_per_mm": lt.stiffness,
            "damping_n_s_per_mm": lt.damping,
            "source": "assumed (docs/dynamics.md)",
        }
    )
    vt = spec.vertical_track
    summary["vertical_track"] = (
        None
        if vt is None
        else {
            "rail_mass_t": vt.rail_mass,
            "stiffness_n_per_mm": vt.stiffness,
            "damping_n_s_per_mm": vt.damping,
            "source": "assumed (docs/vehicles.md, section 6); Hertz constant by Zhai's law for the wheel radius",
        }
    )
    summary["workers"] = nw
    summary["wall_time_s"] = time.perf_counter() - t0
    return DynamicsRun(tuple(results), tuple(critical), summary)


def _result(future, what: str):
    """A task's result; a failure (a contact that does not converge, a wheelset off its tables) is a failed
    solve naming the task."""
    try:
        return future.result()
    except (SolveError, ContactError) as e:
        raise SolveError("dynamics", f"{what}: {e}") from e


#: the share of dynamics.csv's rows written beside the figures (both processes end together: measured, the
#: figures take as long as 45 % of the rows)
_ROWS_BESIDE = 0.3


def write_dynamics(run: DynamicsRun, folder: Path) -> None:
    """``dynamics.csv`` and the figures into ``folder``: a forked process draws the figures and writes the
    last rows of the table while this one writes the first."""
    frame = run.to_dataframe()
    cut = len(frame) - int(_ROWS_BESIDE * len(frame))
    table, rest = folder / "dynamics.csv", folder / ".dynamics.csv.rest"
    with beside("drawing the dynamics figures", _figures_and_rows, run, folder, frame.iloc[cut:], rest):
        write_csv(frame.iloc[:cut], table)
    with open(table, "ab") as out, open(rest, "rb") as tail:
        shutil.copyfileobj(tail, out)
    rest.unlink()


def _figures_and_rows(run: DynamicsRun, folder: Path, rows: pd.DataFrame, path: Path) -> None:
    """The figures of :func:`write_dynamics`, and ``rows`` of its table into ``path`` (no header)."""
    write_csv(rows, path, header=False)
    for route in run.summary["routes"]:
        save(figures.along_track(run.results, route), folder / f"dynamics_along_track_{route}.png")
    save(figures.spread(run.summary), folder / "dynamics_spread.png")
    if run.critical:
        save(figures.stability(run.critical), folder / "dynamics_stability.png")


def verdicts(summary: dict) -> list[tuple[str, str, str, dict, bool]]:
    """``(criterion, metric, where, {old, new, ratio, ...}, met)`` for every criterion of every route and rail.

    A criterion is met when the new rails' seed mean is no higher than the old rails'; the vehicle's own
    metrics (the same under both rails, :data:`SHARED_METRICS`) are judged once.  A summary without new
    rails (``rails: stock``) has no verdict, and so none.
    """
    verdict = summary.get("verdict")
    if not verdict:
        return []
    out = []
    for route, rs in summary["routes"].items():
        for side in RAILS:
            for m in verdict["criteria"]:
                v = rs[side][m]
                if v.get("ratio") is None or (side == "right" and m in SHARED_METRICS):
                    continue
                where = f"{route} route" if m in SHARED_METRICS else f"{route} route, {side} rail"
                name = f"{route}_{m}_no_worse" if m in SHARED_METRICS else f"{route}_{side}_{m}_no_worse"
                out.append((name, m, where, v, bool(v["new"] <= v["old"])))
    return out


def unmet_verdicts(summary: dict) -> list[str]:
    """``"dynamics <where>: <metric> worse on the new rails (...)"`` for every criterion the new rails fail."""
    return [
        f"dynamics {over}: {metric} worse on the new rails (new {v['new']:.4g} vs old {v['old']:.4g}, "
        f"new/old {v['ratio']:.3f}, {v['ratio_range'][0]:.3f}..{v['ratio_range'][1]:.3f} over the seeds)"
        for _, metric, over, v, met in verdicts(summary)
        if not met
    ]


def pareto_dynamics(
    lp: LoadedProblem, profiles: dict[str, dict[str, pd.DataFrame]], ids: list[str], workers: int | None = None
) -> dict:
    """``rpo pareto`` with ``verify.dynamics``: the problem's dynamics block run on each point's rails.

    Parameters
    ----------
    lp : LoadedProblem
        The sweep's problem (its rails are the old ones, its ``dynamics`` block the test).
    profiles : dict
        ``{point id: {"left"/"right": DataFrame with y, z [mm]}}``: the designed rails of the points.
    ids : list of str
        The points to run (the non-dominated ones); a point without profiles is skipped.
    workers : int, optional
        Local worker processes of each point's dynamics (default the block's).

    Returns
    -------
    dict
        ``{id: {"new_no_worse", "worse", "ratios": {route: {rail: {criterion: seed-mean new/old}}}}}``; a point
        whose dynamics fail has ``{"error": message}`` (the stage named) instead.
    """
    spec = lp.problem.dynamics
    old = lp.pair()
    out: dict = {}
    for pid in ids:
        prof = profiles.get(pid)
        if not prof:
            continue
        try:  # one point's failure (its rails, a solve, a worker) is that point's verdict, not the sweep's end
            rails = {
                s: old.rail(s).with_points(
                    prof[s]["y"].to_numpy(float), prof[s]["z"].to_numpy(float), name=f"{pid} {s}"
                )
                if s in prof
                else old.rail(s)
                for s in SIDES
            }
            new = old.with_rails(rails["left"], rails["right"], keep_placement=True)
            s = solve_dynamics(lp, spec, new=new, progress=lambda _m: None, workers=workers).summary
        except RpoError as e:
            out[pid] = {"error": str(e)}
            continue
        out[pid] = {
            "new_no_worse": s["verdict"]["new_no_worse"],
            "worse": s["verdict"]["worse"],
            "ratios": {
                route: {side: {m: rs[side][m].get("ratio") for m in CRITERIA} for side in RAILS}
                for route, rs in s["routes"].items()
            },
            "convergence_largest_change_pct": (s["convergence"] or {}).get("largest_change_pct"),
        }
    return out
