"""The YAML design-problem schema (pydantic models, unknown keys refused, units in every description).

A problem says *what* is to be designed — profiles, track, targets, grinding
limits, verification — never how it becomes a DAE or an NLP.  Every shipped
problem in ``problems/`` is validated by the tests.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

from pydantic import (
    Discriminator,
    Field,
    Tag,
    ValidationInfo,
    field_validator,
    model_validator,
)

from rpo.dynamics.lateral_track import LateralTrack
from rpo.dynamics.turnout import DIVERGING_SPEED_KMH
from rpo.dynamics.vertical import VerticalTrack, hertz_constant
from rpo.limits import positions, too_many_positions
from rpo.problem.schema_base import Strict
from rpo.problem.schema_grinding import GrindPlanSpec
from rpo.problem.schema_life import LifeSpec
from rpo.problem.schema_population import WheelsSpec
from rpo.track import parse_cant

#: the names ``optimize.bounds`` may give (rpo.optimize.variables.design_variables): the parametric ΔR*'s, the
#: B-spline ΔR*'s ``value``, the share and follow bands', the centre roll and the wheelset height
RRD_BOUNDS = ("conicity", "onset", "delta_r_end", "delta_r_end_negative")
BAND_BOUNDS = {
    "share": ("centre", "share_centre", "share_end", "drop_max"),
    "follow": ("centre", "rate", "travel", "rate_end", "knee", "knee_width"),
}
BOUND_NAMES = (*RRD_BOUNDS, "value", *dict.fromkeys(n for b in BAND_BOUNDS.values() for n in b), "roll0", "z_w0")

SCHEMA_VERSION = 1


class ProfileFile(Strict):
    """A profile file and the convention it is written in (text files; SIMPACK files carry their own).

    ``rail: {file: measured/left.csv, units: m, lateral: outward, vertical: down, smooth: auto}``
    """

    file: Annotated[str, Field(min_length=1, description="the file, relative to the problem file")]
    units: Annotated[Literal["mm", "m"], Field(description="length unit of the file's columns")] = "mm"
    lateral: Annotated[
        Literal["inward", "outward", "auto"],
        Field(description="sense of +y: inward = toward the flange (wheel) or the gauge side (rail); auto: wheels"),
    ] = "inward"
    vertical: Annotated[
        Literal["up", "down", "radius_increase", "radius_decrease", "auto"] | None,
        Field(description="sense of +z: rail up/down, wheel radius_increase/radius_decrease, auto; default rpo's"),
    ] = None
    smooth: Annotated[
        str, Field(description="smoothing of measured points: auto (from their noise), none, or a length [mm]")
    ] = "auto"
    outliers: Annotated[
        Literal["refuse", "remove"],
        Field(description="outliers in measured points: refuse (name their lines) or remove (with a warning)"),
    ] = "refuse"

    @field_validator("smooth", mode="before")
    @classmethod
    def _smooth(cls, v: object) -> str:
        from rpo.profiles import Smoothing

        if isinstance(v, bool):
            raise ValueError(
                f"expected auto, none or a smoothing length in mm, got the boolean {v} (YAML reads "
                "unquoted yes/no/on/off/true/false as booleans)"
            )
        if not isinstance(v, str | int | float):
            raise ValueError(f"expected auto, none or a smoothing length in mm, got {v!r}")
        Smoothing.parse(v, "smooth")
        return str(v)

    def convention(self):
        """The file convention (:class:`rpo.profiles.FileConvention`)."""
        from rpo.profiles import FileConvention

        return FileConvention(self.lateral, self.vertical, self.units)

    def smoothing(self):
        """The smoothing (:class:`rpo.profiles.Smoothing`)."""
        from dataclasses import replace

        from rpo.profiles import Smoothing

        return replace(Smoothing.parse(self.smooth), outliers=self.outliers)


def _entry_form(v: object) -> str | None:
    """Which form a profile entry has: a name, a file with its convention, or one per side."""
    if isinstance(v, str):
        return "by-name"
    if isinstance(v, ProfileFile):
        return "with-convention"
    if isinstance(v, dict):
        return "per-side" if ("left" in v or "right" in v) else "with-convention"
    return "per-side" if isinstance(v, Sides) else None


_ENTRY_ERROR = dict(
    custom_error_type="profile_entry",
    custom_error_message="expected a built-in profile name, a file, {file: ..., units: ..., lateral: ..., "
    "vertical: ..., smooth: ...}, or {left: ..., right: ...}",
)


ProfileEntry = Annotated[
    Annotated[str, Tag("by-name")] | Annotated[ProfileFile, Tag("with-convention")],
    Discriminator(_entry_form, **_ENTRY_ERROR),
]


def entry_name(entry: ProfileEntry) -> str:
    """The built-in name or file of a profile entry."""
    return entry if isinstance(entry, str) else entry.file


class Sides(Strict):
    """A profile per side: a built-in name (``rpo.profiles.BUILTIN_NAMES``), a file relative to the problem,
    or a file with its convention (:class:`ProfileFile`)."""

    left: ProfileEntry
    right: ProfileEntry


ProfileSpec = Annotated[
    Annotated[str, Tag("by-name")] | Annotated[ProfileFile, Tag("with-convention")] | Annotated[Sides, Tag("per-side")],
    Discriminator(_entry_form, **_ENTRY_ERROR),
]


class TrackSpec(Strict):
    gauge: Annotated[float, Field(ge=600, le=1800, description="track gauge [mm]")] = 1435.0
    gauge_depth: Annotated[float, Field(ge=0, le=30, description="gauge measuring depth below the top [mm]")] = 14.0
    cant: Annotated[str, Field(description="rail inclination: '1:40', '1/40', '0' or a tangent")] = "1:40"

    @field_validator("cant", mode="before")
    @classmethod
    def _cant(cls, v: object) -> str:

        parse_cant(str(v), "cant")
        return str(v)


class WheelsetSpec(Strict):
    flange_back: Annotated[float, Field(ge=500, le=1800, description="back-to-back distance [mm]")] = 1360.0
    taping_offset: Annotated[float, Field(ge=0, le=150, description="taping line from the flange back [mm]")] = 70.0
    radius: Annotated[float, Field(ge=150, le=1000, description="nominal rolling radius, both wheels [mm]")] = 460.0
    radius_left: Annotated[float | None, Field(ge=150, le=1000, description="left radius [mm]")] = None
    radius_right: Annotated[float | None, Field(ge=150, le=1000, description="right radius [mm]")] = None


class SweepSpec(Strict):
    y_min: Annotated[float, Field(ge=-30, le=0, description="first wheelset displacement [mm]")] = -12.0
    y_max: Annotated[float, Field(ge=0, le=30, description="last wheelset displacement [mm]")] = 12.0
    step: Annotated[float, Field(gt=0, le=1, description="displacement step [mm]")] = 0.1

    @model_validator(mode="after")
    def _size(self) -> SweepSpec:
        n = positions(self.y_min, self.y_max, self.step)
        why = too_many_positions(n, f"step: {(self.y_max - self.y_min) / 1000:.3g}")  # the CLI's --y-range limit
        if why is not None:
            raise ValueError(f"step = {self.step} mm: {why}")
        return self


class ParametricRRDSpec(Strict):
    """ΔR*(y_w) = 2 conicity y_w up to the onset, then a C2 cubic rise to delta_r_end at y_end."""

    kind: Literal["parametric"]
    conicity: Annotated[float, Field(gt=0, lt=1, description="half-slope of ΔR* near the centre [-]")] = 0.06
    onset: Annotated[float, Field(ge=0, description="start of the steeper rise [mm]")] = 4.0
    delta_r_end: Annotated[float, Field(gt=0, description="ΔR*(y_end) [mm]")] = 4.0
    delta_r_end_negative: Annotated[float | None, Field(gt=0, description="-ΔR*(-y_end) [mm]")] = None
    ramp_power: Annotated[
        float | None, Field(ge=3, le=12, description="exponent of the rise after the onset [-]; default 3")
    ] = None


class ReshapedRRDSpec(Strict):
    """The current pair's ΔR, reshaped: its centre slope replaced by the given conicity, blended smoothly."""

    kind: Literal["reshape"]
    conicity: Annotated[float, Field(gt=0, lt=1, description="target half-slope near the centre [-]")] = 0.06
    window: Annotated[
        tuple[float, float], Field(description="full change up to window[0], none beyond window[1] [mm]")
    ] = (3.0, 6.0)
    scale_outer: Annotated[float, Field(gt=0, le=5, description="factor on ΔR beyond the window [-]")] = 1.0
    symmetrise: Annotated[bool, Field(description="use the odd part of the current ΔR")] = True


class ShareBandSpec(Strict):
    """Contact band from the share θ of ΔR* taken by the wheel moving toward its rail (robust default)."""

    kind: Literal["share"]
    centre: Annotated[float, Field(ge=-30, le=30, description="left-rail contact at y_w = 0 [mm]")] = 0.0
    share_centre: Annotated[float, Field(gt=0, lt=1, description="θ at the centre [-]")] = 0.5
    share_end: Annotated[float, Field(gt=0, lt=1, description="θ at |y_w| = y_end [-]")] = 0.7
    drop_max: Annotated[
        float | None,
        Field(gt=0, le=5, description="bound on the radius drop of the wheel moving away from its rail [mm]"),
    ] = None


class PositionBandSpec(Strict):
    """Contact band as the gauge-ward travel of the rail contact point on each rail."""

    kind: Literal["position"]
    centre: Annotated[float, Field(ge=-30, le=30, description="left-rail contact at y_w = 0 [mm]")] = 0.0
    width: Annotated[float, Field(gt=0, le=60, description="gauge-ward travel at |y_w| = y_end [mm]")] = 20.0
    centre_slope: Annotated[float | None, Field(gt=0, description="du/d|y_w| at the centre [-]")] = None
    width_right: Annotated[float | None, Field(gt=0, le=60, description="right-rail travel [mm]")] = None
    centre_slope_right: Annotated[float | None, Field(gt=0, description="right du/d|y_w| [-]")] = None


class FollowBandSpec(Strict):
    """Contact band from the field-ward travel of the contact on the rail the wheelset moves away from.

    ΔR* then fixes the flange-side contact, which may run over the wheel's throat to the flange root
    (the band form for a design range reaching flange-root ΔR*, e.g. ±12 mm).
    """

    kind: Literal["follow"]
    centre: Annotated[float, Field(ge=-30, le=30, description="left-rail contact at y_w = 0 [mm]")] = 0.0
    rate: Annotated[
        float, Field(gt=0, le=5, description="field-ward speed of the followed contact at the centre [-]")
    ] = 0.2
    travel: Annotated[
        float | None, Field(gt=0, le=40, description="field-ward travel at |y_w| = y_end [mm]; default rate*y_end")
    ] = None
    rate_end: Annotated[
        float | None,
        Field(gt=0, le=5, description="field-ward speed beyond the knee [-] (a followed wheel on a conical tread)"),
    ] = None
    knee: Annotated[
        float | None, Field(ge=0, le=20, description="|y_w| where the speed starts to change [mm]; default y_end/4")
    ] = None
    knee_width: Annotated[float, Field(gt=0, le=20, description="length of the change of speed [mm]")] = 1.0


class TargetSpec(Strict):
    rrd: Annotated[ParametricRRDSpec | ReshapedRRDSpec, Field(discriminator="kind")]
    band: Annotated[ShareBandSpec | PositionBandSpec | FollowBandSpec, Field(discriminator="kind")] = ShareBandSpec(
        kind="share"
    )


class LoadCompensationSpec(Strict):
    """Trace ``ΔR_req - factor (ΔR_loaded - ΔR_rigid)`` so that the loaded ΔR nears the requirement."""

    load: Annotated[float, Field(gt=0, le=500000, description="wheel load Q of the compensation [N]")]
    factor: Annotated[
        float, Field(ge=0, le=1, description="share of the loaded deviation taken out of the rigid ΔR [-]")
    ] = 0.2


class DesignSpec(Strict):
    y_end: Annotated[float, Field(gt=0, le=20, description="design range |y_w| <= y_end [mm]")] = 8.0
    margin: Annotated[
        float,
        Field(
            ge=0,
            le=5,
            description="the rails are traced this much beyond y_end, so "
            "that the splice transitions start outside the "
            "design range [mm]",
        ),
    ] = 1.0
    mode: Annotated[Literal["both", "single"], Field(description="design both rails, or one with the other kept")] = (
        "both"
    )
    kept: Annotated[Literal["left", "right"] | None, Field(description="the kept rail (mode single)")] = None
    roll0: Annotated[float, Field(ge=-0.05, le=0.05, description="roll at the centre [rad]")] = 0.0
    transition: Annotated[
        float | None,
        Field(gt=0, le=20, description="length of the clearance ramps beyond the band [mm]; default automatic"),
    ] = None
    gap_tolerance: Annotated[
        float,
        Field(gt=0, le=1, description="a wheel point closer than this to the rail off its designed contact fails [mm]"),
    ] = 0.01
    min_relative_curvature: Annotated[
        float,
        Field(
            ge=0,
            le=0.1,
            description="wanted least wheel-rail relative curvature along the band (of the gap over ±1 mm "
            "patches, rpo.design.curvature), reported as a goal; the ground head beyond the band bends at least "
            "this much [1/mm]",
        ),
    ] = 0.0
    max_contact_angle: Annotated[
        float,
        Field(gt=0.1, lt=1.4, description="the designed contact may run up the flange root to this angle [rad]"),
    ] = 1.0
    load_compensation: Annotated[
        LoadCompensationSpec | None,
        Field(description="trace the rigid ΔR off the requirement so that the loaded ΔR meets it"),
    ] = None

    @model_validator(mode="after")
    def _kept(self) -> DesignSpec:
        if (self.mode == "single") != (self.kept is not None):
            raise ValueError("mode 'single' needs 'kept' (left or right); mode 'both' must not set it")
        return self


class GrindingSpec(Strict):
    removal_only: Annotated[bool, Field(description="metal may only be removed")] = True
    max_removal: Annotated[float, Field(gt=0, le=10, description="largest allowed removal depth [mm]")] = 2.0
    max_gauge_widening: Annotated[
        float,
        Field(ge=0, le=10, description="largest allowed gauge widening per rail at the gauge depth [mm]"),
    ] = 1.0
    plan: Annotated[
        GrindPlanSpec | None,
        Field(description="the grinding plan of rpo grind: machine, tolerance class (docs/grinding.md)"),
    ] = None


class VerifySpec(Strict):
    load: Annotated[float, Field(gt=0, description="vertical wheel load Q per wheel [N]")] = 70000.0
    stress: Annotated[bool, Field(description="compute normal stress (Hertz, Kik-Piotrowski)")] = True
    dynamics: Annotated[bool, Field(description="run old and new rails through the dynamics block's track")] = False
    loaded_bem_step: Annotated[
        float | None,
        Field(
            gt=0,
            le=2,
            description="y_w step of the loaded check with the half-space BEM (0.2 mm cells) at 10 kN and "
            "verify.load, which judges the loaded goals of rpo design and rpo optimize; default 0.5 when the "
            "problem has a loaded goal, else no BEM check (set it to make one) [mm]",
        ),
    ] = None


# -- dynamics (rpo dynamics, verify.dynamics; docs/dynamics.md) ----------------------------------------------
class IrregularitySpec(Strict):
    """Seeded random track irregularities (lateral alignment and cross level, German spectra)."""

    level: Annotated[Literal["none", "low", "high"], Field(description="spectrum level")] = "low"
    seeds: Annotated[
        int | list[Annotated[int, Field(ge=0)]],
        Field(description="random seeds of the realisations: a list, or a count n (seeds 1..n)"),
    ] = 5
    scale: Annotated[float, Field(ge=0, le=5, description="factor on the amplitudes [-]")] = 1.0

    @field_validator("seeds")
    @classmethod
    def _some(cls, v: int | list[int]) -> int | list[int]:
        if isinstance(v, int) and v < 1:
            raise ValueError(f"{v}: a count of seeds must be >= 1")
        if isinstance(v, list) and (not v or len(set(v)) != len(v)):
            raise ValueError(f"{v}: expected distinct seeds, at least one")
        return v

    @property
    def seed_list(self) -> list[int]:
        """The seeds as a list."""
        return list(range(1, self.seeds + 1)) if isinstance(self.seeds, int) else list(self.seeds)


class TangentTrackSpec(Strict):
    kind: Literal["tangent"]
    length: Annotated[float, Field(gt=30, le=5000, description="track length [m]")] = 200.0


class CurveTrackSpec(Strict):
    kind: Literal["curve"]
    radius: Annotated[float, Field(gt=50, le=1e5, description="curve radius [m]")] = 2000.0
    cant: Annotated[float, Field(ge=0, le=200, description="cant of the outer rail [mm]")] = 100.0
    transition: Annotated[float, Field(ge=0, le=1000, description="length of each clothoid transition [m]")] = 60.0
    arc: Annotated[float, Field(ge=0, le=5000, description="length of the circular arc [m]")] = 100.0
    lead: Annotated[float, Field(gt=30, le=1000, description="tangent before the curve [m]")] = 40.0
    trail: Annotated[float, Field(ge=0, le=1000, description="tangent after the curve [m]")] = 20.0
    direction: Annotated[Literal["left", "right"], Field(description="direction of the curve")] = "left"


class RouteSpec(Strict):
    """A route through the turnout and its speed."""

    name: Annotated[Literal["through", "diverging"], Field(description="route through the turnout")]
    speed: Annotated[
        float | None,
        Field(
            gt=0,
            le=500,
            description="running speed [km/h]; default: dynamics.speed on the through route, the permitted "
            "50 km/h of a 1:12 turnout on the diverging route",
        ),
    ] = None

    def resolved_speed(self, speed: float) -> float:
        """The route's speed [km/h], ``speed`` being the block's."""
        if self.speed is not None:
            return self.speed
        return speed if self.name == "through" else DIVERGING_SPEED_KMH


class TurnoutTrackSpec(Strict):
    """A CN60 1:12 single turnout, on its through and/or diverging route (docs/dynamics.md)."""

    kind: Literal["turnout"]
    length: Annotated[float, Field(gt=30, le=5000, description="track length [m]")] = 200.0
    toe: Annotated[float, Field(gt=25, description="position of the switch toe along the track [m]")] = 100.0
    side: Annotated[Literal["left", "right"], Field(description="side of the through-route switch rail")] = "right"
    routes: Annotated[list[RouteSpec], Field(min_length=1, description="routes run, each with its speed")] = [
        RouteSpec(name="through")
    ]
    station_spacing: Annotated[
        float | None,
        Field(
            gt=0,
            le=5,
            description="spacing of the contact stations along the switch panel [m]; default: "
            "the converged spacing of docs/dynamics.md",
        ),
    ] = None

    @field_validator("routes")
    @classmethod
    def _distinct(cls, v: list[RouteSpec]) -> list[RouteSpec]:
        names = [r.name for r in v]
        if len(set(names)) != len(names):
            raise ValueError(f"{names}: each route at most once")
        return v


class LateralTrackSpec(Strict):
    """Lateral flexibility of the track under each wheelset (rpo.dynamics.lateral_track; its defaults, assumed)."""

    mass: Annotated[float, Field(gt=0, le=10, description="rails and sleepers moving with a wheelset [t]")] = (
        LateralTrack.mass
    )
    stiffness: Annotated[
        float, Field(gt=0, le=1e6, description="lateral support stiffness under a wheelset, both rails [N/mm]")
    ] = LateralTrack.stiffness
    damping: Annotated[
        float, Field(ge=0, le=1e5, description="lateral support damping under a wheelset, both rails [N s/mm]")
    ] = LateralTrack.damping

    def model(self) -> LateralTrack:
        """The lateral track these values describe."""
        return LateralTrack(self.mass, self.stiffness, self.damping)


class VerticalTrackSpec(Strict):
    """A bounce DOF per wheelset on a lumped vertical track (rpo.dynamics.vertical; its defaults, assumed); the
    Hertz constant follows the wheelset's nominal rolling radius."""

    rail_mass: Annotated[
        float, Field(gt=0, le=10, description="rails and sleepers moving with a wheelset, both rails [t]")
    ] = VerticalTrack.rail_mass
    stiffness: Annotated[
        float, Field(gt=0, le=1e7, description="vertical support stiffness under a wheelset, both rails [N/mm]")
    ] = VerticalTrack.stiffness
    damping: Annotated[
        float, Field(ge=0, le=1e6, description="vertical support damping under a wheelset, both rails [N s/mm]")
    ] = VerticalTrack.damping

    def model(self, wheel_radius: float) -> VerticalTrack:
        """The vertical track these values describe, with the Hertz constant of a ``wheel_radius`` [mm] wheel."""
        return VerticalTrack(self.rail_mass, self.stiffness, self.damping, hertz_constant(wheel_radius))


class RunRailsSpec(Strict):
    run: Annotated[str, Field(description="design run folder with rail_left.csv / rail_right.csv (relative)")]


class DynamicsSpec(Strict):
    """Vehicle dynamics through a track, on the problem's rails (old) and the designed rails (new)."""

    vehicle: Annotated[
        Literal["manchester", "emu_crh380a"],
        Field(description="vehicle parameter set (rpo.dynamics.vehicle.VEHICLES; sources in docs/vehicles.md)"),
    ] = "manchester"
    model: Annotated[Literal["vehicle", "bogie", "wheelset"], Field(description="model size")] = "vehicle"
    speed: Annotated[
        float, Field(gt=0, le=500, description="running speed [km/h] (a turnout's through route by default)")
    ] = 120.0
    friction: Annotated[float, Field(gt=0, le=1, description="wheel-rail coefficient of friction [-]")] = 0.4
    track: Annotated[TangentTrackSpec | CurveTrackSpec | TurnoutTrackSpec, Field(discriminator="kind")] = (
        TurnoutTrackSpec(kind="turnout")
    )
    irregularities: IrregularitySpec = IrregularitySpec()
    rails: Annotated[
        Literal["stock", "design"] | RunRailsSpec,
        Field(
            description="stock: the problem's rails only; design: also the rails the design problem designs; "
            "{run: folder}: also the rails of a design run"
        ),
    ] = "design"
    lateral_track: Annotated[
        LateralTrackSpec | None,
        Field(description="a lateral DOF of the track under each wheelset ({} for the defaults); null: rigid rails"),
    ] = None
    vertical_track: Annotated[
        VerticalTrackSpec | None,
        Field(
            description="a bounce DOF per wheelset on a lumped vertical track ({} for the defaults): the blade's "
            "lowering shows as wheel-load changes; null: static loads and the roll balance's transfer"
        ),
    ] = None
    y_max: Annotated[float, Field(gt=3, le=25, description="contact tables cover |y_w| <= y_max [mm]")] = 12.0
    y_max_blade: Annotated[
        float | None,
        Field(
            gt=3,
            le=25,
            description="on a turnout, the tables of each route reach this far toward its switch blade [mm] "
            "(near the toe the flange runs against the lowered blade); default y_max",
        ),
    ] = None
    y_step: Annotated[float, Field(gt=0, le=0.5, description="contact table step [mm]")] = 0.1
    output_step: Annotated[float, Field(gt=0, le=0.1, description="output time step [s]")] = 0.005
    integrator: Annotated[
        Literal["cvodes", "rk45"],
        Field(
            description="cvodes: the model compiled, BDF on its exact Jacobian (rpo.dynamics.compiled); rk45: the "
            "numpy model under RK45, a route's passages batched (the reference; always with a vertical track)"
        ),
    ] = "cvodes"
    critical_speed: Annotated[bool, Field(description="compute the linear critical speed on each rail")] = True
    speed_range: Annotated[
        tuple[float, float], Field(description="speed range searched for the critical speed [km/h]")
    ] = (50.0, 500.0)
    convergence: Annotated[
        bool, Field(description="also run at half the station spacing (turnout): the verdict's convergence pair")
    ] = True
    convergence_seeds: Annotated[
        int, Field(ge=1, description="how many of the seeds (the first ones) run at half the spacing")
    ] = 1
    workers: Annotated[
        int, Field(ge=0, le=64, description="local worker processes for the passages (0, 1: this process)")
    ] = 2

    @field_validator("rails")
    @classmethod
    def _run_folder(cls, v: object, info: ValidationInfo) -> object:
        if isinstance(v, RunRailsSpec):
            folder = (info.context or {}).get("base", Path(".")) / v.run
            if not folder.is_dir():
                raise ValueError(f"run {v.run!r}: no such folder (paths are relative to this file)")
            if not any((folder / f"rail_{s}.csv").is_file() for s in ("left", "right")):
                raise ValueError(f"run {v.run!r}: no rail_left.csv or rail_right.csv in {folder}")
        return v

    @model_validator(mode="after")
    def _check(self) -> DynamicsSpec:
        lo, hi = self.speed_range
        if not 0 < lo < hi:
            raise ValueError(f"speed_range = {self.speed_range}: expected [low, high] km/h with 0 < low < high")
        if isinstance(self.track, TurnoutTrackSpec) and self.track.toe + 30.0 > self.track.length:
            raise ValueError(
                f"track.toe = {self.track.toe} m: the track ({self.track.length} m) must go on >= 30 m "
                "after the toe, so that the whole vehicle (21.6 m) passes the 7.1 m switch panel"
            )
        if self.y_max_blade is not None and self.y_max_blade < self.y_max:
            raise ValueError(
                f"y_max_blade = {self.y_max_blade} mm is below y_max = {self.y_max} mm: the blade side's tables "
                "would end short of the others'"
            )
        return self


class DynamicsProblem(Strict):
    """A dynamics-only problem: the dynamics block run on a design problem's rails (old) and design (new)."""

    schema_version: Literal[1]
    name: Annotated[str, Field(min_length=1, pattern=r"^[A-Za-z0-9_.-]+$", description="run name")]
    description: str = ""
    design_problem: Annotated[str, Field(description="the design problem (YAML, relative to this file)")]
    dynamics: DynamicsSpec

    @field_validator("design_problem")
    @classmethod
    def _exists(cls, v: str, info: ValidationInfo) -> str:
        base = (info.context or {}).get("base", Path("."))
        if not (base / v).is_file():
            raise ValueError(f"{v!r}: no such design problem file (paths are relative to this file)")
        return v


class GoalsSpec(Strict):
    """Acceptance goals, reported as met or not in summary.json (never used to hide a result)."""

    rrd_error_pct: Annotated[float, Field(gt=0, description="largest acceptable RRD error [%]")] = 1.0
    conicity_3mm: Annotated[tuple[float, float], Field(description="conicity band at 3 mm amplitude [-]")] = (
        0.05,
        0.08,
    )
    max_jump_mm: Annotated[float, Field(gt=0, description="largest contact jump in the design range [mm]")] = 1.0
    rrd_error_pct_loaded: Annotated[
        dict[float, float] | None,
        Field(description="largest acceptable loaded RRD error [%] by wheel load [N] (judged by the BEM check)"),
    ] = None
    conicity_3mm_loaded: Annotated[
        tuple[float, float] | None, Field(description="band of the loaded conicity at 3 mm, at every checked load [-]")
    ] = None
    no_conformal_patch: Annotated[
        bool, Field(description="no patch wider than 1.25 x the Hertz width of a R300 crown at the same load")
    ] = False

    @field_validator("rrd_error_pct_loaded")
    @classmethod
    def _loaded_errors(cls, v: dict[float, float] | None) -> dict[float, float] | None:
        for load, pct in (v or {}).items():
            if not 0 < load <= 500000:  # the range of design.load_compensation.load
                raise ValueError(f"load {load:g} N: expected a wheel load in (0, 500000] N as the key")
            if not pct > 0:
                raise ValueError(f"{load:g} N: {pct:g} %: expected an acceptable error > 0 %")
        return v

    @field_validator("conicity_3mm_loaded", "conicity_3mm")
    @classmethod
    def _band(cls, v: tuple[float, float] | None) -> tuple[float, float] | None:
        if v is not None and not 0 <= v[0] < v[1]:
            raise ValueError(f"{list(v)}: expected [low, high] with 0 <= low < high")
        return v


class WeightsSpec(Strict):
    """Weights of the objective terms (each term divided by its scale, see docs/optimization.md)."""

    f_rrd: Annotated[float, Field(ge=0, description="RRD error of ΔR* against the required RRD (scale 1 %)")] = 10.0
    f_conicity: Annotated[float, Field(ge=0, description="conicity outside the goal window (scale 0.01)")] = 10.0
    f_stress: Annotated[float, Field(ge=0, description="Hertz p_max / worn rail's KP p_max (scale 1)")] = 0.1
    f_removal: Annotated[float, Field(ge=0, description="removed area of both rails (scale 10 mm^2)")] = 0.1
    f_conformity: Annotated[
        float, Field(ge=0, description="clearance/conformity shortfall, see optimize.conformity (scale 1)")
    ] = 1.0
    f_population: Annotated[
        float, Field(ge=0, description="the wheels: fleet's conicity at 3 mm outside its window (scale 0.01)")
    ] = 0.0


class ConformitySpec(Strict):
    """Clearance/conformity constraint: the gap to the rail at >= distance from the contact is >= gap."""

    distance: Annotated[float, Field(gt=0, le=20, description="distance d from the contact point [mm]")] = 5.0
    gap: Annotated[float, Field(gt=0, le=1, description="smallest gap δ at distance d or more [mm]")] = 0.03


class ParetoSpec(Strict):
    """Pareto sweep settings (rpo pareto)."""

    divisions: Annotated[
        int,
        Field(
            ge=0,
            le=12,
            description="simplex divisions of the traded weights, per design range (0: no weighted NLP points, "
            "with several design ranges the start designs only)",
        ),
    ] = 4
    epsilon_points: Annotated[
        int, Field(ge=0, le=20, description="ε-constraint points on f_stress and on f_removal")
    ] = 6
    workers: Annotated[int, Field(ge=1, le=64, description="local worker processes")] = 2
    max_iter: Annotated[int, Field(ge=1, le=2000, description="Ipopt iteration limit per point (warm started)")] = 20
    goal_constraints: Annotated[
        bool,
        Field(description="every point constrained to the problem's RRD and conicity goals (ε on f_rrd, f_conicity)"),
    ] = True
    rrd_share: Annotated[
        float,
        Field(
            gt=0,
            le=1,
            description="share of the RRD-error budget left by the load compensation that f_rrd may use [-]",
        ),
    ] = 0.5
    design_ranges: Annotated[
        list[Annotated[float, Field(gt=0, le=20)]] | None,
        Field(
            description="design ranges |y_w| <= Y swept as a decision [mm], each at most design.y_end "
            "(default: design.y_end only); the requirement is the problem's over each range",
            min_length=1,
            max_length=24,
        ),
    ] = None
    knee_candidates: Annotated[
        int,
        Field(
            ge=1,
            le=20,
            description="knee candidates whose loaded goals the half-space BEM judges at most, in knee order, "
            "optimize.pareto.workers at a time (20-60 s each on the flagship)",
        ),
    ] = 8
    knee_rrd_error_loaded_pct: Annotated[
        float | None,
        Field(
            gt=0,
            le=100,
            description="largest RRD error at verify.load the knee may have by the half-space BEM [%]: a knee "
            "candidate above it is passed over for the next (default: the problem's goals only)",
        ),
    ] = None
    load_factors: Annotated[
        list[Annotated[float, Field(ge=0, le=1)]] | None,
        Field(
            description="load compensation factors swept as a decision with every design range, besides "
            "design.load_compensation.factor (default: that factor only) [-]",
            min_length=1,
            max_length=8,
        ),
    ] = None

    @model_validator(mode="after")
    def _points_to_sweep(self) -> ParetoSpec:
        # divisions 0 leaves each case's start design only: with one case, no front to choose from
        if self.divisions == 0 and len(self.design_ranges or ()) < 2 and not self.load_factors:
            raise ValueError(
                "divisions: 0 sweeps only the start designs of the design ranges and load factors: give at "
                "least two design_ranges, or load_factors, or divisions >= 1"
            )
        return self


class OptimizeSpec(Strict):
    """The design NLP (rpo optimize / rpo pareto); every field has a default, the block is optional."""

    method: Annotated[Literal["shooting", "collocation"], Field(description="transcription of the DAE")] = "shooting"
    form: Annotated[
        Literal["parametric", "bspline"],
        Field(description="ΔR* as the target's own form, or as a monotone cubic B-spline (its values are variables)"),
    ] = "parametric"
    coefficients: Annotated[
        int, Field(ge=6, le=12, description="B-spline coefficients of ΔR* per side of the centre (form: bspline)")
    ] = 8
    weights: WeightsSpec = WeightsSpec()
    bounds: Annotated[
        dict[str, tuple[float, float]],
        Field(description="variable bounds by name (conicity, onset, centre, share_end, ...); z_w0 relative [mm]"),
    ] = {}
    free_roll: Annotated[
        bool | None, Field(description="centre roll as a variable; default: when the two rails differ")
    ] = None
    step: Annotated[float, Field(gt=0.01, le=0.5, description="output / collocation grid in |y_w| [mm]")] = 0.1
    idas_tol: Annotated[float, Field(gt=0, le=1e-3, description="IDAS tolerance in the NLP [-]")] = 1e-6
    max_iter: Annotated[int, Field(ge=1, le=2000, description="Ipopt iteration limit")] = 60
    hessian: Annotated[
        Literal["gauss-newton", "limited-memory"],
        Field(
            description="Hessian of the Lagrangian: gauss-newton (shooting: damped, the trace's 2nd derivatives "
            "dropped; collocation: exact, reduced to the design variables) or L-BFGS"
        ),
    ] = "gauss-newton"
    screening: Annotated[
        int,
        Field(ge=0, le=4096, description="Sobol candidates of the band screened before a cold Ipopt start (0: none)"),
    ] = 128
    conformity: ConformitySpec = ConformitySpec()
    pareto: ParetoSpec = ParetoSpec()

    @field_validator("bounds")
    @classmethod
    def _bounds(cls, v: dict[str, tuple[float, float]]) -> dict[str, tuple[float, float]]:
        import difflib

        for name, (lo, hi) in v.items():
            if name not in BOUND_NAMES:
                close = difflib.get_close_matches(name, BOUND_NAMES, n=1, cutoff=0.6)
                hint = f"did you mean {close[0]!r}?" if close else f"expected one of {', '.join(BOUND_NAMES)}"
                raise ValueError(f"{name!r} names no variable of the design NLP; {hint}")
            if not lo <= hi:
                raise ValueError(f"{name}: [{lo}, {hi}] is reversed; expected [lower, upper] with lower <= upper")
        return v

    @field_validator("screening")
    @classmethod
    def _power_of_two(cls, v: int) -> int:
        if v and v & (v - 1):
            raise ValueError(f"{v} is not a power of 2 (a Sobol set is balanced only at 2^k points); use 0 or 2^k")
        return v


class Problem(Strict):
    """A rail grinding design problem."""

    schema_version: Literal[1]
    name: Annotated[str, Field(min_length=1, pattern=r"^[A-Za-z0-9_.-]+$", description="run name")]
    description: str = ""
    wheel: ProfileSpec
    rail: ProfileSpec
    track: TrackSpec = TrackSpec()
    wheelset: WheelsetSpec = WheelsetSpec()
    placement: Literal["track", "assembled"] = "track"
    sweep: SweepSpec = SweepSpec()
    target: TargetSpec
    design: DesignSpec = DesignSpec()
    grinding: GrindingSpec = GrindingSpec()
    verify: VerifySpec = VerifySpec()
    goals: GoalsSpec = GoalsSpec()
    dynamics: DynamicsSpec | None = None
    optimize: OptimizeSpec = OptimizeSpec()
    wheels: WheelsSpec | None = None
    life: LifeSpec | None = None

    @field_validator("wheel", "rail")
    @classmethod
    def _profile_exists(cls, v: ProfileSpec, info: ValidationInfo) -> ProfileSpec:
        from rpo.profiles import BUILTIN_NAMES, is_builtin

        base = (info.context or {}).get("base", Path("."))
        entries = [v.left, v.right] if isinstance(v, Sides) else [v]
        for e in entries:
            n = entry_name(e)
            if is_builtin(n):
                if isinstance(e, ProfileFile):
                    raise ValueError(f"{n!r} is a built-in profile: it has no file convention (write just {n})")
            elif not (base / n).exists():
                raise ValueError(
                    f"{n!r} is neither a built-in profile ({', '.join(BUILTIN_NAMES)}) "
                    f"nor a file (paths are relative to the problem file)"
                )
        return v

    @model_validator(mode="after")
    def _ranges(self) -> Problem:
        if self.design.y_end + self.design.margin > min(-self.sweep.y_min, self.sweep.y_max):
            raise ValueError(
                f"design.y_end + margin = {self.design.y_end + self.design.margin} mm lies outside the sweep "
                f"[{self.sweep.y_min}, {self.sweep.y_max}] mm"
            )
        if self.optimize.weights.f_population > 0 and self.wheels is None:
            raise ValueError("optimize.weights.f_population > 0 needs a wheels: block (the fleet it is over)")
        if self.verify.dynamics and self.dynamics is None:
            raise ValueError("verify.dynamics is true but the problem has no dynamics block")
        return self

    def load_checks(self) -> list[tuple[tuple, str]]:
        """What the run would refuse that spans several blocks, as ``(field path, why)`` pairs (empty: none).

        :func:`rpo.problem.yamlfile.validate` reports each at the line of its field.
        """
        found: list[tuple[tuple, str]] = []
        if self.wheelset.flange_back >= self.track.gauge:
            found.append(
                (
                    ("wheelset", "flange_back"),
                    f"{self.wheelset.flange_back} mm is not smaller than track.gauge = {self.track.gauge} mm: "
                    "the wheelset cannot stand in the track",
                )
            )
        band = self.target.band.kind
        rrd = ("value",) if self.optimize.form == "bspline" else RRD_BOUNDS
        usable = (*rrd, *BAND_BOUNDS.get(band, ()), "roll0", "z_w0")
        for name in self.optimize.bounds:
            if name not in usable:
                found.append(
                    (
                        ("optimize", "bounds", name),
                        f"no variable of this problem's NLP (target.band.kind {band}, optimize.form "
                        f"{self.optimize.form}); it would be ignored: expected one of {', '.join(usable)}",
                    )
                )
        return found
