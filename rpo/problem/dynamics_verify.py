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

import sys
import time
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
from rpo.problem.workers import InProcess, LocalProcesses, tick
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
) -> DynamicsRun:
    """Run a dynamics block on the rails of ``lp`` (and ``new``); no files written.

    The fields and critical speeds go first (every one an independent task), then the passages; the
    number of local worker processes is ``workers`` (default the block's ``workers``).
    """
    t0 = time.perf_counter()
    pairs = dynamics_pairs(lp, spec, new, base)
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
    field_tasks = {
        (r, rail): FieldTask(rail, pair, cases[r], route_grid(spec, cases[r]), vehicle.wheel_load, spacings)
        for r, _ in routes
        for rail, pair in pairs.items()
    }
    lo, hi = spec.speed_range
    crit_args = [
        (rail, pair, vehicle, spec.model, spec.friction, y_w, (lo / 3.6e-3, hi / 3.6e-3))
        for rail, pair in pairs.items()
    ]
    passages = []
    for r, kmh in routes:
        for sp in spacings:
            for seed in seeds if sp == spacing else seeds[: spec.convergence_seeds]:
                case = replace(track_case(spec, r, seed), spacing=sp)
                for rail, pair in pairs.items():
                    radius = 0.5 * (pair.wheelset.radius_left + pair.wheelset.radius_right)
                    p = Passage(
                        rail,
                        seed,
                        vehicle,
                        spec.model,
                        case,
                        kmh / 3.6e-3,
                        spec.friction,
                        radius,
                        spec.output_step,
                        lateral,
                        None if spec.vertical_track is None else spec.vertical_track.model(radius),
                        spec.integrator,
                    )
                    passages.append(((r, rail, sp), p))
    nw = spec.workers if workers is None else workers
    total = len(field_tasks) + len(passages) + (len(crit_args) if spec.critical_speed else 0)
    progress(
        f"  {spec.model} ({vehicle.name}), routes {', '.join(f'{r} {k:g} km/h' for r, k in routes)}, "
        f"{len(seeds)} seeds, rails {', '.join(pairs)}: {total} tasks on "
        + (f"{nw} local processes" if nw > 1 else "this process")
    )
    done = [0]
    ticks = [0, PASSAGE_TICKS * len(passages)]  # the passages' progress: ticks told, ticks in all

    def show(what: str) -> None:
        share = f", passages {100 * ticks[0] // max(ticks[1], 1)} % simulated" if ticks[0] else ""
        sys.stderr.write(f"\r  dynamics: {done[0]}/{total} tasks done ({what}){share}".ljust(78))
        if done[0] == total:
            sys.stderr.write("\n")
        sys.stderr.flush()

    def tell(what: str) -> None:
        done[0] += 1
        show(what)

    def ticked(n: int, _total: int) -> None:
        ticks[0] = min(ticks[0] + n, ticks[1])
        if done[0] < total:
            show("passages running")

    with _executor(nw, total, ticked) as ex:
        futs = {ex.submit(build_field, task): key for key, task in field_tasks.items()}
        fields = {}
        for f, key in futs.items():
            for sp, fld in _result(f, f"contact field of the {key[0]} route, {key[1]} rails").items():
                fields[(*key, sp)] = fld
            tell(f"field {key[0]}/{key[1]}")
        # compiled passages (CVODES) are independent: one task per contact field (a route's rails and spacing),
        # so that each field is compiled once.  Otherwise the passages of a route (both rails, every seed and
        # spacing: one vehicle at one speed) are integrated together (run_passages: one right-hand-side call
        # steps all of them), in as many tasks per route as there are workers for it: a batch costs about what
        # its hardest passage costs alone; with a vertical track a batch runs its passages one after another
        groups: dict[tuple, list] = {}
        for i, (key, p) in enumerate(passages):
            groups.setdefault(key if p.compiled else key[0], []).append((i, key, p))
        if any(p.compiled for _, p in passages):
            batches = list(groups.values())
        else:
            parts = max(len(m) for m in groups.values()) if spec.vertical_track is not None else -(-nw // len(groups))
            batches = [m[i::parts] for m in groups.values() for i in range(min(max(parts, 1), len(m)))]

        # the longest simulated batches first (the workers take tasks in order), the critical speeds last: they
        # run beside the longest batch instead of ahead of it
        def simulated(batch: list) -> float:
            return sum(p.case.layout.length / p.speed for _, _, p in batch)

        pass_futs = []
        for b in sorted(batches, key=simulated, reverse=True):
            fut = ex.submit(run_passages, tuple(p for _, _, p in b), tuple(fields[k] for _, k, _ in b), tick)
            pass_futs.append((fut, b[0][1][0], [i for i, _, _ in b]))
        crit_futs = [ex.submit(run_critical_speed, *a) for a in crit_args] if spec.critical_speed else []
        done_passages: dict[int, PassageResult] = {}
        pending = {f: (route, order) for f, route, order in pass_futs}
        while pending:  # as the batches end, telling their workers' ticks meanwhile (the simulated time)
            for f in ex.wait(list(pending), 1.0):
                route, order = pending.pop(f)
                if not pending:  # the last batch's closing ticks may still be queued
                    ticks[0] = ticks[1]
                done_passages.update(zip(order, _result(f, f"passages of the {route} route"), strict=True))
                for _ in order:
                    tell(f"passages {route}")
            ex.drain(ticked, ticks[1])
        results = [done_passages[i] for i in range(len(passages))]  # in the order of the passages
        critical = []
        for f in crit_futs:
            critical.append(_result(f, "critical speed"))
            tell("critical speed")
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


def write_dynamics(run: DynamicsRun, folder: Path) -> None:
    """``dynamics.csv`` and the figures into ``folder``."""
    run.to_dataframe().to_csv(folder / "dynamics.csv", index=False, float_format="%.6g")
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
