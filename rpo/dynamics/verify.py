"""Old rail versus new rail: the same vehicle through the same track on both, assessed as EN 14363 does.

The verdict is made of independent *passages* (one route, one set of rails, one irregularity seed, one
station spacing of the switch panel), each condensed by :func:`assess` into the :data:`METRICS`; the
caller runs them wherever it likes (the problem layer uses its worker layer) and :func:`summarise`
combines them: per route and metric the old and new seed means, their range over the seeds, the new/old
ratio per seed (mean and range), the verdict, and the convergence pair (the ratios at the default station
spacing and at half of it).

Task functions (module level, picklable arguments): :func:`build_field` (the contact fields of a route
on one set of rails at its station spacings), :func:`run_passages` (the passages of a route, integrated together),
:func:`run_passage` and :func:`run_critical_speed`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Literal

import numpy as np
import pandas as pd

from rpo.contact.pair import WheelRailPair
from rpo.dynamics import assessment as std
from rpo.dynamics.compiled import CompiledField, compiled_field
from rpo.dynamics.lateral_track import LateralTrack
from rpo.dynamics.model import DynamicsModel
from rpo.dynamics.simulate import Simulation, simulate, simulate_batch
from rpo.dynamics.stability import CRITICAL_SPEED_AMPLITUDE, growth_rate, reported_critical_speed
from rpo.dynamics.tables import DEFAULT_SPACING, N_PATCHES, ContactField, contact_field, route_field, route_fields
from rpo.dynamics.track import TrackLayout
from rpo.dynamics.turnout import CN60_NO12, SwitchGeometry
from rpo.dynamics.vehicle import ModelKind, Vehicle
from rpo.dynamics.vertical import VerticalTrack
from rpo.errors import SolveError
from rpo.profiles.profile import Side

__all__ = [
    "CRITERIA",
    "METRICS",
    "PASSAGE_TICKS",
    "RAILS",
    "SHARED_METRICS",
    "FieldTask",
    "Passage",
    "PassageResult",
    "TrackCase",
    "assess",
    "build_field",
    "contact_field_for",
    "run_critical_speed",
    "run_passage",
    "run_passages",
    "summarise",
    "worse_criteria",
]

Route = Literal["through", "diverging"]

#: metric -> description, per rail (the wheels running on it); every one is judged old against new (higher =
#: worse).  The track-shift force (axle) and the ride metrics (car body) are the vehicle's, the same under both rails
METRICS = {
    "max_lateral_force_n": "largest |Y| of the rail's wheels, 20 Hz low pass, over the assessed section [N]",
    "max_derailment_quotient": "largest (Y/Q)_2m of the rail's wheels (EN 14363: 20 Hz, 2 m sliding mean every "
    "0.5 m, 99.85 % percentile) over the assessed section [-]",
    "max_track_shift_force_n": "largest |(ΣY)_2m| of any axle (as Y/Q) over the assessed section [N]",
    "max_nadal_utilisation": "largest (Y/Q)_2m / Nadal limit at the flange patch's contact angle (2 m means; "
    "0 where that angle is below 0.7 rad: no flange contact) [-]",
    "max_vertical_force_n": "largest Q of the rail's wheels, 20 Hz low pass, 99.85 % percentile [N]",
    "mean_wear_index_n": "mean wear number Tγ (all patches of a wheel) over the rail's wheels and the assessed "
    "section [N]",
    "rcf_damage_index": "WLRM RCF damage per wheel passage (1 = the function's peak; per patch, summed per wheel), "
    "mean over the assessed section, summed over the rail's wheels [-]",
    "rms_acc_lat_carbody": "r.m.s. car-body floor lateral acceleration over the bogies, 0.4-10 Hz "
    "(EN 14363), worse end, whole passage [m/s^2]",
    "comfort": "Sperling ride index W_z, lateral, car-body floor over the bogies (worse end), whole passage [-]",
    "comfort_cc_y": "largest EN 12299 continuous comfort C_c,y (5 s r.m.s. of the W_d-weighted floor "
    "lateral acceleration), whole passage [m/s^2]",
}
#: the metrics on which new rails must be no worse (``rpo dynamics`` exits 3 naming the one that is)
CRITERIA = (
    "max_lateral_force_n",
    "max_derailment_quotient",
    "max_track_shift_force_n",
    "mean_wear_index_n",
    "rcf_damage_index",
    "rms_acc_lat_carbody",
    "comfort",
)


@dataclass(frozen=True)
class TrackCase:
    """The track of a passage: layout, and where the rail profile changes (a turnout) if anywhere.

    Attributes
    ----------
    layout : TrackLayout
    kind : {"tangent", "curve", "turnout"}
    toe : float
        Track position of the switch toe [mm] (turnout only).
    side : {"left", "right"}
        Side of the through-route switch blade (turnout only): the turnout's hand, its diverging route
        turning toward this side.
    route : {"through", "diverging"}
        Route through the turnout.
    spacing : float or None
        Station spacing of the switch panel's contact field [mm]; None: :data:`DEFAULT_SPACING`.
    geometry : SwitchGeometry
        The switch panel.
    """

    layout: TrackLayout
    kind: Literal["tangent", "curve", "turnout"]
    toe: float = 0.0
    side: Side = "right"
    route: Route = "through"
    spacing: float | None = None
    geometry: SwitchGeometry = CN60_NO12

    @property
    def blade_side(self) -> Side:
        """The rail on which this route's wheels meet a switch blade: the straight blade on the through
        route (``side``), the curved blade against the other stock rail on the diverging route."""
        if self.route == "through":
            return self.side
        return "left" if self.side == "right" else "right"

    @property
    def zone(self) -> tuple[float, float] | None:
        """Track range assessed [mm]: the switch panel (through route) or the lead curve from the toe to the
        crossing angle (diverging route) of a turnout; None (the whole passage) elsewhere."""
        if self.kind != "turnout":
            return None
        end = self.geometry.length if self.route == "through" else self.geometry.lead_curve_length
        return self.toe, self.toe + end


def contact_field_for(pair: WheelRailPair, case: TrackCase, y_w: np.ndarray, wheel_load: float) -> ContactField:
    """Contact tables of the rail sections of ``case`` for one set of rails."""
    if case.kind != "turnout":
        return contact_field([pair], [0.0], y_w, wheel_load, ["plain"])
    spacing = DEFAULT_SPACING if case.spacing is None else case.spacing
    return route_field(pair, case.blade_side, case.toe, y_w, wheel_load, spacing, case.geometry)


@dataclass(frozen=True)
class FieldTask:
    """The contact fields of one route on one set of rails at one or more station spacings (a task).

    A station shared by several spacings is swept once (:func:`rpo.dynamics.tables.route_fields`); each
    spacing's field continues its contacts along its own stations, the coarsest (the run's own) exactly as
    that spacing's alone.
    """

    rail: str
    pair: WheelRailPair
    case: TrackCase
    y_w: np.ndarray
    wheel_load: float
    spacings: tuple[float | None, ...] = (None,)


def build_field(task: FieldTask) -> dict[float | None, ContactField]:
    """Task: the contact field of ``task`` at each of its spacings, ``{spacing: field}``, every station swept
    once (:func:`rpo.dynamics.tables.route_fields`)."""
    case = task.case
    if case.kind != "turnout":
        field = contact_field_for(task.pair, case, task.y_w, task.wheel_load)
        return {sp: field for sp in task.spacings}
    spacing = [DEFAULT_SPACING if sp is None else sp for sp in task.spacings]
    fields = route_fields(task.pair, case.blade_side, case.toe, task.y_w, task.wheel_load, spacing, case.geometry)
    return dict(zip(task.spacings, fields, strict=True))


@dataclass(frozen=True)
class Passage:
    """One passage (a task): ``vehicle`` over ``case`` on one set of rails, one irregularity seed."""

    rail: str
    seed: int
    vehicle: Vehicle
    kind: ModelKind
    case: TrackCase
    speed: float
    friction: float
    radius: float
    output_step: float = 0.005
    lateral: LateralTrack | None = None
    vertical: VerticalTrack | None = None
    integrator: Literal["cvodes", "rk45"] = "cvodes"

    @property
    def compiled(self) -> bool:
        """Whether the passage runs on the compiled model under CVODES (not with a vertical track)."""
        return self.integrator == "cvodes" and self.vertical is None


@dataclass(frozen=True)
class PassageResult:
    """What a passage returns: its time histories (``Simulation.table`` and times), metrics and costs."""

    passage: Passage
    t: np.ndarray
    table: dict
    metrics: dict[str, float]
    wall_time: float
    n_rhs: int

    def to_dataframe(self) -> pd.DataFrame:
        """Long format: one row per output time and wheelset, labelled with route, rail and seed."""
        k, m = self.table["x"].shape
        cols = {
            "route": self.passage.case.route,
            "rail": self.passage.rail,
            "seed": self.passage.seed,
            "spacing_mm": np.nan if self.passage.case.spacing is None else self.passage.case.spacing,
            "wheelset": np.tile(np.arange(1, m + 1), k),
            "time": np.repeat(self.t, m),
        }
        for c, v in self.table.items():
            if np.shape(v) == (k, m):
                cols[c] = np.asarray(v).ravel()
        return pd.DataFrame(cols)


def _offsets(vehicle: Vehicle, kind: ModelKind) -> tuple[float, float]:
    """Rear and front wheelset positions relative to the vehicle centre [mm]."""
    if kind == "wheelset":
        return 0.0, 0.0
    span = vehicle.semi_wheelbase + (vehicle.bogie_semi_spacing if kind == "vehicle" else 0.0)
    return -span, span


#: progress ticks per passage of :func:`run_passages` (its simulated time in percent)
PASSAGE_TICKS = 100


def run_passage(p: Passage, field: ContactField) -> PassageResult:
    """Task: simulate one passage over the whole track and :func:`assess` it."""
    return run_passages((p,), (field,))[0]


def run_passages(
    passages: tuple[Passage, ...], fields: tuple[ContactField, ...], tick: Callable[[int], None] | None = None
) -> list[PassageResult]:
    """Task: passages of one vehicle, model and speed over one route (their rails, seeds, station spacings
    differ), each :func:`assess`-ed; ``fields[j]`` is the contact field of ``passages[j]``.

    Compiled passages (:attr:`Passage.compiled`) run one after another under CVODES, each distinct field
    compiled once.  The others are integrated together by :func:`~rpo.dynamics.simulate.simulate_batch` —
    each with the steps it takes alone, one right-hand-side call for all — their wall time shared out equally;
    with a vertical track one at a time (the batched model has none).  ``tick(n)`` is told the progress in
    :data:`PASSAGE_TICKS` per passage (the simulated time in percent), :data:`PASSAGE_TICKS` times the number
    of passages in all."""
    if passages[0].compiled:
        compiled: dict[int, CompiledField] = {}
        out = []
        for p, f in zip(passages, fields, strict=True):
            if id(f) not in compiled:
                compiled[id(f)] = compiled_field(f)
            out += _integrate((p,), (f,), tick, partial(_cvodes, field=compiled[id(f)]))
        return out
    if len(passages) > 1 and any(p.vertical is not None for p in passages):
        return [r for p, f in zip(passages, fields, strict=True) for r in run_passages((p,), (f,), tick)]
    return _integrate(passages, fields, tick, simulate_batch)


def _cvodes(models, duration, output_step, names, progress, field: CompiledField) -> list[Simulation]:
    """One compiled passage under CVODES (the ``integrate`` of :func:`_integrate`)."""
    try:
        return [simulate(models[0], duration, output_step=output_step, method="CVODES", field=field, progress=progress)]
    except SolveError as e:
        raise SolveError("dynamics", f"{names[0]}: {e}") from e


def _integrate(passages, fields, tick, integrate) -> list[PassageResult]:
    """Build the passages' models, ``integrate(models, duration, output_step, names, progress)`` them (a list of
    :class:`~rpo.dynamics.simulate.Simulation`) and assess them."""
    models = []
    for p, field in zip(passages, fields, strict=True):
        rear, _ = _offsets(p.vehicle, p.kind)
        models.append(
            DynamicsModel(
                p.vehicle,
                p.kind,
                field,
                p.case.layout,
                p.speed,
                p.friction,
                radius=p.radius,
                x0=-rear + 1.0,
                lateral=p.lateral,
                vertical=p.vertical,
            )
        )
    p0 = passages[0]
    rear, front = _offsets(p0.vehicle, p0.kind)
    names = [
        f"passage {p.case.route}/{p.rail}/seed {p.seed}" + (f"/{p.case.spacing:g} mm" if p.case.spacing else "")
        for p in passages
    ]
    duration = (p0.case.layout.length - 2.0 - (front - rear)) / p0.speed
    told = [0]

    def advanced(fraction: float) -> None:
        k = int(fraction * PASSAGE_TICKS)
        if tick is not None and k > told[0]:
            tick((k - told[0]) * len(passages))
            told[0] = k

    sims = integrate(models, duration, output_step=p0.output_step, names=names, progress=advanced)
    out = []
    for p, sim in zip(passages, sims, strict=True):
        metrics = assess(sim.table, p.output_step, p.speed, p.case.zone, p.friction)
        out.append(PassageResult(p, sim.t, sim.table, metrics, sim.wall_time / len(passages), sim.n_rhs))
    return out


def run_critical_speed(
    rail: str, pair: WheelRailPair, vehicle: Vehicle, kind: ModelKind, friction: float, y_w: np.ndarray, speeds
) -> dict:
    """Task: the critical speed on straight, perfect track of the plain rail, and the growth-rate curve.

    The value is :func:`rpo.dynamics.stability.reported_critical_speed`'s: the eigenvalue critical speed of
    the model linearised by the describing function of a 3 mm wheelset oscillation (EN 15302's amplitude);
    the curve is the largest growth rate at that amplitude against speed.  Returns ``{"rail", "speed" [mm/s,
    inf if stable over the range], "amplitude" [mm], "method", "curve": (speeds, rates)}``.
    """
    t0 = time.perf_counter()
    plain = contact_field([pair], [0.0], y_w, vehicle.wheel_load, ["plain"])
    straight = TrackLayout.tangent(1e7)
    r0 = 0.5 * (pair.wheelset.radius_left + pair.wheelset.radius_right)

    def make(v: float) -> DynamicsModel:
        return DynamicsModel(vehicle, kind, plain, straight, v, friction, radius=r0)

    rep = reported_critical_speed(make, *speeds)
    vs = np.linspace(*speeds, 16)
    curve = (vs, np.array([growth_rate(make(v), CRITICAL_SPEED_AMPLITUDE, "harmonic")[0] for v in vs]))
    return {
        "rail": rail,
        "speed": float("inf") if rep["value_kmh"] is None else float(rep["value_kmh"]) / 3.6e-3,
        "amplitude": float(rep["amplitude_mm"]),
        "method": str(rep["method"]),
        "curve": curve,
        "wall_time": time.perf_counter() - t0,
    }


# -- the assessment of one passage ------------------------------------------------------------------------
def _in(v: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """The samples of ``v`` (all wheelsets) inside the assessed section."""
    return np.asarray(v)[mask]


def _patch_columns(table: dict, name: str, side: str) -> list[np.ndarray]:
    """Per-patch columns ``name_side_k`` (every patch slot) where the table has them, else ``name_side``."""
    per_patch = [table[f"{name}_{side}_{k}"] for k in range(N_PATCHES) if f"{name}_{side}_{k}" in table]
    return per_patch or [table[f"{name}_{side}"]]


def assess(
    table: dict,
    dt: float,
    speed: float,
    zone: tuple[float, float] | None,
    friction: float,
) -> dict[str, dict[str, float]]:
    """The :data:`METRICS` of one passage from its time histories, per rail.

    Parameters
    ----------
    table : dict
        ``Simulation.table`` (arrays of shape (k output times, m wheelsets); ``x`` in m, accelerations m/s^2).
    dt : float
        Output step [s].
    speed : float
        Running speed [mm/s] (the sliding means' spacing along the track is ``speed * dt``).
    zone : (float, float) or None
        Assessed track range [mm] (force, wear, RCF metrics); None: the whole passage.
    friction : float
        Coefficient of friction for Nadal's limit [-].

    Returns
    -------
    dict
        ``{"left": {metric: value}, "right": {...}}``: the wheels on that rail (every wheelset); the axle's
        track-shift force and the car body's ride metrics are the vehicle's, the same under both rails.
    """
    ds = speed * dt
    x_mm = np.asarray(table["x"]) * 1e3
    inside = np.ones_like(x_mm, dtype=bool) if zone is None else (x_mm >= zone[0]) & (x_mm <= zone[1])
    x_2m = std.sliding_mean(x_mm, ds)
    inside_2m = np.ones_like(x_2m, dtype=bool) if zone is None else (x_2m >= zone[0]) & (x_2m <= zone[1])
    sum_y = np.asarray(table["track_shift_force"])
    sum_y_2m = std.sliding_mean(std.low_pass(sum_y, dt), ds)
    floor = np.asarray(table["acc_lat_floor"] if "acc_lat_floor" in table else table["acc_lat_carbody"])
    ends = _bogie_columns(floor)
    nan = float("nan")
    shared = {
        "max_track_shift_force_n": std.section_value(_in(sum_y_2m, inside_2m)),
        "rms_acc_lat_carbody": max(
            (float(np.sqrt(np.mean(std.band_pass(floor[:, j], dt, 0.4, 10.0) ** 2))) for j in ends), default=nan
        ),
        "comfort": max((std.sperling_index(floor[:, j], dt, "lateral") for j in ends), default=nan),
        "comfort_cc_y": max((float(np.max(std.comfort_cc(floor[:, j], dt, "Wd"))) for j in ends), default=nan),
    }
    out = {}
    for s in ("left", "right"):
        Y = std.low_pass(table[f"lateral_force_{s}"], dt)
        Q = std.low_pass(table[f"vertical_force_{s}"], dt)
        yq_2m = std.sliding_mean(std.derailment_quotient(Y, Q), ds)
        gamma_2m = std.sliding_mean(table[f"flange_angle_{s}"], ds)
        # Nadal's quotient judges flange contact: where the 2 m mean angle is a tread's or a flange root's the
        # limit is small or negative and the quotient meaningless (no climb), so it counts as 0 there
        on_flange = gamma_2m >= FLANGE_ANGLE
        limit = std.nadal_limit(np.where(on_flange, gamma_2m, FLANGE_ANGLE), friction)
        wear = _patch_columns(table, "wear_index", s)
        damage = sum(std.rcf_damage(c) for c in wear)  # the WLRM damage of each patch, summed per wheel
        out[s] = {
            "max_lateral_force_n": std.section_value(_in(Y, inside), None),
            "max_derailment_quotient": std.section_value(_in(yq_2m, inside_2m), absolute=False),
            "max_nadal_utilisation": std.section_value(
                _in(np.where(on_flange, yq_2m / limit, 0.0), inside_2m), absolute=False
            ),
            "max_vertical_force_n": std.section_value(_in(Q, inside)),
            "mean_wear_index_n": float(np.mean(_in(sum(wear), inside))),
            "rcf_damage_index": float(np.sum(_zone_mean(damage, inside))),
            **shared,
        }
    return out


def _zone_mean(v: np.ndarray, inside: np.ndarray) -> np.ndarray:
    """Per wheelset (column) the mean of ``v`` over its samples inside the zone (0 where it has none)."""
    n = inside.sum(axis=0)
    return np.where(n > 0, np.sum(np.where(inside, v, 0.0), axis=0) / np.maximum(n, 1), 0.0)


def _bogie_columns(floor: np.ndarray) -> list[int]:
    """Columns of distinct finite floor accelerations (one per bogie: the leading wheelset of each)."""
    cols: list[int] = []
    for j in range(floor.shape[1]):
        if np.isfinite(floor[:, j]).all() and not any(np.array_equal(floor[:, j], floor[:, i]) for i in cols):
            cols.append(j)
    return cols


# -- the verdict -------------------------------------------------------------------------------------------
RAILS = ("left", "right")


def _spread(values: list[float]) -> dict:
    v = np.asarray(values, dtype=float)
    ok = v[np.isfinite(v)]
    if ok.size == 0:
        return {"mean": None, "range": None}
    return {"mean": float(np.mean(ok)), "range": [float(np.min(ok)), float(np.max(ok))]}


def _compare(results: list[PassageResult], side: str, metric: str) -> dict:
    """``{old, new, old_range, new_range, ratio, ratio_range, seeds}`` of one metric of one rail over the seeds:
    the seed means with their ranges, ``ratio`` = new mean / old mean, ``ratio_range`` that of the per-seed ratios."""
    by = {(r.passage.rail, r.passage.seed): r.metrics[side][metric] for r in results}
    seeds = sorted({s for _, s in by})
    out: dict = {"seeds": seeds}
    for rail in ("old", "new"):
        if any(k[0] == rail for k in by):
            sp = _spread([by.get((rail, s), np.nan) for s in seeds])
            out[rail], out[f"{rail}_range"] = sp["mean"], sp["range"]
    if out.get("old") and out.get("new") is not None:
        # the ratio of the seed means (the verdict compares the means); the per-seed ratios give its range
        ratios = [by[("new", s)] / by[("old", s)] for s in seeds if ("new", s) in by and by.get(("old", s))]
        out["ratio"], out["ratio_range"] = out["new"] / out["old"], _spread(ratios)["range"]
    return out


def worse_criteria(routes: dict) -> list[str]:
    """``"<route> route[, <rail> rail]: <metric> (new vs old, ratio, seed range)"`` where the new rails are worse.

    Worse = the new rails' seed mean above the old rails'; the vehicle-level metrics (the same under both
    rails) are named once, under the left rail.
    """
    out = []
    for route, rs in routes.items():
        for side in RAILS:
            for m in CRITERIA:
                v = rs[side][m]
                if side == "right" and m in SHARED_METRICS:
                    continue
                where = f"{route} route" if m in SHARED_METRICS else f"{route} route, {side} rail"
                if v.get("ratio") is not None and v["new"] > v["old"]:
                    out.append(
                        f"{where}: {m} (new {v['new']:.4g} vs old {v['old']:.4g}, new/old "
                        f"{v['ratio']:.3f}, over the seeds {v['ratio_range'][0]:.3f}..{v['ratio_range'][1]:.3f})"
                    )
    return out


def summarise(
    results: list[PassageResult],
    critical: list[dict],
    vehicle: Vehicle,
    friction: float,
    default_spacing: float | None,
    half_spacing: float | None,
) -> dict:
    """Combine passages and critical speeds into the ``summary.json`` of a verdict.

    ``routes[route][rail][metric]`` is ``{old, new, old_range, new_range, ratio, ratio_range, seeds}`` (seed
    means, their ranges, the new/old ratio of the means and the range of the per-seed ratios).  Passages at
    ``half_spacing`` (if any) only enter ``convergence``: per route, rail and criterion the ratio at the two
    spacings on the seeds run at both, and its change [%].
    """
    main = [r for r in results if r.passage.case.spacing == default_spacing]
    fine = [r for r in results if half_spacing is not None and r.passage.case.spacing == half_spacing]
    routes: dict = {}
    for route in dict.fromkeys(r.passage.case.route for r in main):
        rr = [r for r in main if r.passage.case.route == route]
        p = rr[0].passage
        routes[route] = {
            "speed_kmh": p.speed * 3.6e-3,
            "track": p.case.layout.description,
            "assessed_x_m": None if p.case.zone is None else [p.case.zone[0] * 1e-3, p.case.zone[1] * 1e-3],
            **{side: {m: _compare(rr, side, m) for m in METRICS} for side in RAILS},
        }
    worse = worse_criteria(routes)
    crit = {c["rail"]: c for c in critical}
    summary: dict = {
        "vehicle": {"name": vehicle.name, "source": vehicle.source, "wheel_load_n": vehicle.wheel_load},
        "friction": friction,
        "rails": sorted({r.passage.rail for r in main}),
        "seeds": sorted({r.passage.seed for r in main}),
        "station_spacing_mm": default_spacing,
        "limits": {
            "track_shift_force_n": std.prudhomme_limit(vehicle.wheel_load),
            "derailment_quotient": std.YQ_LIMIT,
        },
        "routes": routes,
        "critical_speed_kmh": {
            **{r: (None if not np.isfinite(c["speed"]) else c["speed"] * 3.6e-3) for r, c in crit.items()},
            "amplitude_mm": next(iter(crit.values()))["amplitude"] if crit else None,
            "method": next(iter(crit.values()))["method"]
            + " (eigenvalues of the model linearised by the describing function of a wheelset oscillation of that"
            " amplitude), plain rail, straight track",
        }
        if crit
        else None,
        "verdict": {"criteria": list(CRITERIA), "worse": worse, "new_no_worse": not worse}
        if any(r.passage.rail == "new" for r in main)
        else None,
        "metrics": METRICS,
        "left_out": [
            item
            for item in LEFT_OUT
            if not (item == LEFT_OUT_VERTICAL and any(r.passage.vertical is not None for r in results))
        ],
    }
    summary["convergence"] = _convergence(main, fine, routes, default_spacing, half_spacing) if fine else None
    summary["wall_time_passages_s"] = float(sum(r.wall_time for r in results))
    summary["rhs_evaluations"] = int(sum(r.n_rhs for r in results))
    return summary


#: contact angle from which a patch is a flange contact for Nadal's quotient [rad] (40 degrees: the LMA
#: flange flank is at about 70 degrees, its tread below 0.2 rad; with mu = 0.4 Nadal's limit there is 0.34)
FLANGE_ANGLE = 0.7
#: what the verdict leaves out (docs/dynamics.md, "Limitations"), stated in every summary
#: what is left out without a vertical track (not stated when the passages have one)
LEFT_OUT_VERTICAL = (
    "vertical dynamics (dynamics.vertical_track not set): no bounce DOF, no track model under the wheelsets; the "
    "wheel loads are static plus the roll-balance transfer, so the blade's lowering shows in the contact geometry, "
    "not as wheel-load changes"
)
LEFT_OUT = (
    "the turnout's crossing panel (frog, check rails): the passages run on plain rail beyond the switch panel",
    LEFT_OUT_VERTICAL,
    "the blade's lowering against its top width and the stock-rail undercut are assumed (no published table found)",
)
#: the metrics that are the vehicle's (axle, car body), the same under both rails
SHARED_METRICS = ("max_track_shift_force_n", "rms_acc_lat_carbody", "comfort", "comfort_cc_y")
#: largest change of a new/old ratio between the default station spacing and half of it for a converged verdict [%]
CONVERGED_PCT = 5.0


def _convergence(main: list, fine: list, routes: dict, spacing: float | None, half: float | None) -> dict:
    """The ratios at the default spacing and at half of it, per route, rail and criterion, and their change."""
    conv: dict = {"spacing_mm": [spacing, half], "ratios": {}, "change_pct": {}}
    seeds: set = set()
    for route in routes:
        fr = [r for r in fine if r.passage.case.route == route]
        ss = {r.passage.seed for r in fr}
        seeds |= ss
        mr = [r for r in main if r.passage.case.route == route and r.passage.seed in ss]
        conv["ratios"][route], conv["change_pct"][route] = {}, {}
        for side in RAILS:
            conv["ratios"][route][side], conv["change_pct"][route][side] = {}, {}
            for m in CRITERIA:
                a, b = _compare(mr, side, m).get("ratio"), _compare(fr, side, m).get("ratio")
                conv["ratios"][route][side][m] = [a, b]
                conv["change_pct"][route][side][m] = None if not (a and b) else 100.0 * (b / a - 1.0)
    conv["seeds"] = sorted(seeds)
    changes = [abs(c) for rs in conv["change_pct"].values() for sd in rs.values() for c in sd.values() if c is not None]
    conv["largest_change_pct"] = max(changes) if changes else None
    conv["converged"] = bool(changes) and max(changes) < CONVERGED_PCT
    return conv
