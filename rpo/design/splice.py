"""Splice a designed rail segment into the stock rail, keeping the wheel clear; removal depth and checks.

Beyond both ends of the designed band the new rail follows the lowest wheel
surface of the wheelset poses of the design range, up to :data:`RESERVE` beyond
it (:func:`wheel_envelope`; on the band it *is* the design, since a rail is the
envelope of its wheel's positions), lowered by a clearance that grows from 0 at
the band end over a ramp length. Poses traced farther out (the tracing margin)
shape the band's ends but are not kept clear: a wheelset beyond the design
range may meet the stock gauge face with its flange (ordinary flange contact).
That curve ``E`` and the stock rail ``f`` are joined by a smooth minimum::

    z_new = E - ψ(E - f),   ψ' = S5((x + δ) / 2δ),  ψ(-δ) = 0

``ψ`` is convex with ``0 <= ψ' <= 1`` and ``ψ(x) >= max(0, x)``, so ``z_new <=
min(E, f)`` (metal is only removed), ``z_new`` is C2 there, equals ``E`` where
``E <= f - δ`` (the band is lowered by ``δ`` before splicing so that it is met
exactly) and ``f`` where ``E >= f + δ``, and ``z_new'' = (1 - ψ') E'' + ψ' f'' -
ψ'' (E' - f')^2 <= 0`` wherever ``E`` and ``f`` are concave. Metal is removed
only where a wheel of the design range would otherwise come within the
clearance of the rail (the gauge face in front of the flange root, a field
shoulder under the wheel's field side). The ramp lengths are chosen per end so
that no wheel position comes within the gap tolerance anywhere but at its
designed contact (:func:`second_contacts`) and the ground width is convex
(derivation in ``docs/inverse_design.md``).

The removal reported is the depth along the normal of the new surface.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from rpo.contact.pair import wheelset_to_track
from rpo.contact.sweep import MIN_SEPARATION
from rpo.design.integrate import DesignTrace
from rpo.design.kinematics import DesignGeometry
from rpo.design.rounding import open_head
from rpo.errors import SolveError
from rpo.profiles.profile import Profile, Side
from rpo.track import RailPlacement

__all__ = [
    "SplicedRail",
    "SecondContact",
    "vertical_gap",
    "least_removal_shift",
    "splice_rail",
    "second_contacts",
    "normal_removal",
    "monotone_check",
    "convexity_check",
    "concave_intervals",
    "wheel_envelope",
    "cleared_range",
    "rounding_radius",
    "RESERVE",
    "TRANSITIONS",
    "BLEND",
]

#: candidate lengths of the clearance ramps beyond the band, shortest first [mm]
TRANSITIONS = (1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 16.0)
#: half width δ of the smooth minimum joining the extended design to the stock [mm]
BLEND = 0.02
#: grid step of the new rail where it differs from the stock [mm]
SPLICE_STEP = 0.05
#: backward travel of a contact point tolerated as "stationary" [mm]
FOLD_TOLERANCE = 1e-3
#: removal depth above which the rail counts as ground (the ground width) [mm]
GROUND_DEPTH = 1e-3
#: rail-frame z'' above this counts as concave [1/mm]: a 10 m concave radius, 40 times below the worn
#: CN60's hollow (4e-3 /mm) and above the rounding of second differences on the 0.05 mm grid (~1e-5)
CONCAVE_TOLERANCE = 1e-4
#: the rail beyond the band is kept this many gap tolerances under the lowest wheel surface, so that a
#: wheel position that runs along that surface stays outside the secondary-contact tolerance
CLEARANCE_FACTOR = 2.0
#: the wheels are kept clear of the new rail for wheelset positions up to this much beyond the design range,
#: whatever the tracing margin [mm]: the wheel at y_end itself then stays off the gauge face cut for the wheel
#: at y_end + RESERVE -- on the flagship 0.245 mm (vertically, at margin 1.5 mm), 1.7 times its loaded approach at
#: y_w = 12 mm and 83.4 kN (0.144 mm); with the 2 gap tolerances alone (0.02 mm) the service load would press a
#: second patch onto the gauge face at the end of the design range (the shipped flagship's loaded contact runs onto
#: the flange from y_w = 12.3 mm)
RESERVE = 0.25
#: wheel sampling of the clearance check [mm]
CLEARANCE_STEP = 0.1
#: convex corners of the spliced rail are rounded to this fraction of the sharpest arc it should keep (the traced
#: band's, or a new head's): below 1 so that those arcs are left as they are (sampled, the band's turns a few %
#: faster than the DAE's κ_r at its ends; a stock R13 sampled on steep parts reads R11.4 on the worn CN60)
ROUND_FRACTION = 0.8
#: the sharpest convex arc of new 60E1 and CN60 heads (their gauge corner) [mm]
HEAD_CORNER_RADIUS = 13.0


@dataclass(frozen=True)
class SecondContact:
    """A wheel point other than the designed contact within the gap tolerance of the rail.

    ``y_w`` wheelset position [mm]; ``side``; ``y_rail`` its place on the rail (rail frame) [mm];
    ``y_wheel`` on the wheel [mm]; ``gap`` vertical gap there (negative: the wheel would cut in) [mm].
    """

    y_w: float
    side: Side
    y_rail: float
    y_wheel: float
    gap: float

    def describe(self) -> str:
        """One line naming position, place and gap."""
        return (
            f"{self.side} wheel at y_w = {self.y_w:+.2f} mm comes within {self.gap:.4f} mm of the rail at "
            f"y = {self.y_rail:.2f} mm (wheel y = {self.y_wheel:.2f} mm), away from its designed contact"
        )


@dataclass(frozen=True)
class SplicedRail:
    """A designed rail joined to its stock rail.

    Attributes
    ----------
    side : {"left", "right"}
    profile : Profile
        The new rail, in the stock rail's profile frame.
    y : ndarray
        Rail-frame lateral positions where the new rail may differ from the stock [mm].
    removal : ndarray
        Removal depth along the new surface normal at ``y`` [mm]
        (> 0 metal removed; never < 0 beyond spline rounding, by construction).
    design_region : (float, float)
        Lateral extent of the traced contact band [mm].
    transition : (float, float)
        Widths of the ground region beyond the band on the field and gauge side [mm].
    concave : ndarray
        Positions within the ground width where the new head is concave [mm].
    extension : dict
        ``{"field": ramp, "gauge": ramp}``: the clearance ramp lengths chosen from :data:`TRANSITIONS` [mm].
    ground : (float, float)
        Ground width: first and last position with removal > :data:`GROUND_DEPTH` [mm].
    concave_width : float
        Width of the concave parts within the ground width [mm].
    notes : tuple of str
        Why the extensions were chosen when no candidate met every requirement.
    """

    side: Side
    profile: Profile
    y: np.ndarray
    removal: np.ndarray
    design_region: tuple[float, float]
    transition: tuple[float, float]
    concave: np.ndarray
    extension: dict
    ground: tuple[float, float]
    concave_width: float
    notes: tuple[str, ...] = ()

    @property
    def max_removal(self) -> float:
        """Largest removal depth [mm]."""
        return float(np.max(self.removal))

    @property
    def min_removal(self) -> float:
        """Smallest removal depth; negative = metal would be added [mm]."""
        return float(np.min(self.removal))

    @property
    def area(self) -> float:
        """Removed cross-section area (negative parts counted negative) [mm^2]."""
        return float(np.trapezoid(self.removal, self.y))


def _stock_in_track(stock: Profile, placement: RailPlacement) -> tuple[np.ndarray, np.ndarray]:
    """Stock rail head as ``Z(Y)`` samples in the track frame, ``Y`` increasing."""
    y = np.linspace(stock.y_min, stock.y_max, 8001)
    Y, Z = placement.to_track(y, stock.height(y))
    order = np.argsort(Y)
    return Y[order], Z[order]


def vertical_gap(trace: DesignTrace, side: Side, stock: Profile, placement: RailPlacement) -> np.ndarray:
    """Track-frame vertical distance from the designed contact locus up to the stock rail per ``y_w`` [mm]."""
    Ys, Zs = _stock_in_track(stock, placement)
    Y, Z = trace.data[f"Y_{side}"], trace.data[f"Z_{side}"]
    return np.interp(Y, Ys, Zs) - Z


def least_removal_shift(
    trace: DesignTrace, stocks: dict[Side, Profile], placements: dict[Side, RailPlacement], below: float = BLEND
) -> float:
    """Vertical translation ``dz`` of the design (of ``z_w``) putting it ``below`` under the stock at the closest point.

    ``dz = min over the designed sides and y_w of (Z_stock - Z_design) - below``;
    moving the design by ``dz`` leaves the least metal removed with the band
    at least ``below`` [mm] under the stock (so that the smooth join of
    :func:`splice_rail` leaves the band exact). In mode ``"both"`` the
    translation is exact (both rails move together and the contact problem is
    invariant).
    """
    gap = min(np.min(vertical_gap(trace, s, stocks[s], placements[s])) for s in trace.designed_sides())
    return float(gap - below / np.cos(max(abs(placements[s].cant) for s in trace.designed_sides())))


def normal_removal(new_y: np.ndarray, new_z: np.ndarray, new_slope: np.ndarray, stock: Profile) -> np.ndarray:
    """Depth from the new surface to the stock surface along the new surface's outward normal [mm].

    Solves ``z_stock(y + t n_y) = z + t n_z`` for ``t`` by Newton's method
    (vectorised), ``n = (-z', 1) / sqrt(1 + z'^2)``.
    """
    k = 1.0 / np.sqrt(1.0 + new_slope**2)
    ny, nz = -new_slope * k, k
    t = (stock.height(new_y) - new_z) * nz  # first guess: vertical gap projected
    for _ in range(20):
        yy = np.clip(new_y + t * ny, stock.y_min, stock.y_max)
        f = stock.height(yy) - (new_z + t * nz)
        df = stock.slope(yy) * ny - nz
        step = f / df
        t = t - step
        if np.max(np.abs(step)) < 1e-12:
            break
    return t


def monotone_check(trace: DesignTrace, tolerance: float = FOLD_TOLERANCE) -> None:
    """Single-point contact needs the rail contact to move monotonically with ``y_w``.

    The left rail's contact moves gauge-ward (``u`` increasing) as ``y_w``
    increases, the right rail's field-ward (``u`` decreasing). A contact that
    stays put (a stationary point, as on the field side of many real pairs) is
    allowed, and so is retracing the same surface (within ``tolerance`` [mm]);
    turning back onto a different surface is not.

    Raises
    ------
    SolveError
        ``stage="target"``: the traced rail folds back (the band or ΔR* is
        not compatible with the wheel: the followed contact turns back).
    """
    for side in trace.designed_sides():
        u, z = trace.data[f"y_rail_{side}"], trace.data[f"z_rail_{side}"]
        if side == "right":
            u, z = u[::-1], z[::-1]
        back = np.maximum.accumulate(u) - u
        if back.max() <= tolerance:
            continue
        uk, zk, _ = trace.rail_points(side)
        retraced = back > tolerance
        dz = np.abs(np.interp(u[retraced], uk, zk) - z[retraced])
        if dz.max() > tolerance:
            y = trace.y_w if side == "left" else trace.y_w[::-1]
            k = int(np.argmax(retraced))
            raise SolveError("target", _fold_message(trace, side, y, u, k, back.max(), dz.max()))


def _fold_message(trace: DesignTrace, side: Side, y: np.ndarray, u: np.ndarray, k: int, back: float, apart: float):
    """Why the traced rail folds: on the flange side, the contact runs across the wheel too slowly (§11)."""
    head = (
        f"the {side} rail contact turns back by {back:.3f} mm (first at y_w = {y[k]:.2f} mm, u = {u[k]:.3f} mm) "
        f"on a different surface ({apart:.3f} mm apart): the designed rail would fold over itself"
    )
    flange_side = (y[k] > 0) == (side == "left")
    j = int(np.argmin(np.abs(trace.y_w - y[k])))
    if flange_side and 0 < j < trace.y_w.size - 1:
        q = trace.data[f"y_wheel_{side}"]
        uu = trace.data[f"y_rail_{side}"]
        h = trace.y_w[j + 1] - trace.y_w[j - 1]
        dq = abs(q[j + 1] - q[j - 1]) / h
        advance = (1.0 if side == "left" else -1.0) * (uu[j + 1] - uu[j - 1]) / h  # gauge-ward, per |y_w|
        material = dq - advance  # ds_r = ds_w + v_t, lateral parts
        gamma = float(np.degrees(abs(trace.data[f"gamma_{side}"][j])))
        return (
            f"{head}. The flange-side contact (angle {gamma:.0f} deg, wheel y = {q[j]:.2f} mm) runs across the "
            f"wheel at {dq:.2f} mm per mm of y_w, no faster than the wheel itself moves across the rail "
            f"(~{material:.2f}): ΔR* does not rise fast enough for this throat (docs/inverse_design.md §11). "
            f"Lower ΔR*(y_end) or end the range before the contact reaches this angle"
        )
    return (
        f"{head} (multi-point contact). The prescribed band makes the wheel's radius grow faster (or slower) than "
        f"ΔR* allows on the other side: change the band width/share or ΔR*"
    )


def convexity_check(y: np.ndarray, z: np.ndarray, slope: np.ndarray) -> np.ndarray:
    """Positions where a traced curve turns the wrong way (concave head, rail-frame curvature > 0) [mm].

    The tangent angle ``atan(slope)`` must decrease with ``y`` (clockwise
    turning) for a convex head.
    """
    theta = np.arctan(slope)
    dtheta = np.diff(theta)
    bad = dtheta > 1e-9
    return 0.5 * (y[1:] + y[:-1])[bad]


def concave_intervals(y: np.ndarray, curvature: np.ndarray, tolerance: float = CONCAVE_TOLERANCE) -> list:
    """Intervals ``(y_from, y_to)`` of a sampled curve where its curvature exceeds ``tolerance`` (concave) [mm]."""
    bad = np.concatenate([[False], curvature > tolerance, [False]])
    edges = np.diff(bad.astype(np.int8))
    starts, ends = np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0] - 1
    return [(float(y[a]), float(y[b])) for a, b in zip(starts, ends, strict=True)]


def _smooth_min(E: np.ndarray, f: np.ndarray, delta: float = BLEND) -> np.ndarray:
    """``E - ψ(E - f)``: C2 smooth minimum, exact outside ``|E - f| < δ``, never above ``min(E, f)``."""
    x = np.clip(E - f, -delta, delta)
    t = (x + delta) / (2.0 * delta)
    # ψ(x) = 2δ ∫_0^t S5 = 2δ (t^6 - 3 t^5 + 2.5 t^4), continued by x beyond +δ
    psi = 2.0 * delta * t**4 * (2.5 + t * (-3.0 + t))
    psi = np.where(E - f >= delta, E - f, psi)
    return E - psi


def _rows(trace: DesignTrace, y_range: tuple[float, float] | None) -> np.ndarray:
    """Indices of the traced poses with ``y_w`` in ``y_range`` [mm] (all of them for ``None``)."""
    lo, hi = (trace.y_w[0], trace.y_w[-1]) if y_range is None else y_range
    return np.nonzero((trace.y_w >= lo - 1e-9) & (trace.y_w <= hi + 1e-9))[0]


def _wheel_points(geometry: DesignGeometry, side: Side):
    """Wheel samples (field end to flange tip) in the wheelset frame, and their wheel coordinates."""
    wheel = geometry.wheel(side)
    probe = np.linspace(wheel.y_min, wheel.y_max, 4001)
    tip = float(probe[int(np.argmax(wheel.height(probe)))])
    q = np.arange(wheel.y_min, tip, CLEARANCE_STEP)
    Yp, Zp = geometry.wheel_placement(side).to_wheelset(q, wheel.height(q))
    return q, Yp, Zp


def _wheel_in_rail_frame(trace: DesignTrace, side: Side, geometry: DesignGeometry, rows: np.ndarray):
    """Wheel samples of the traced poses ``rows`` in the rail frame: ``(q, y_rail, z_rail)``, shapes (n,), (k, n)."""
    q, Yp, Zp = _wheel_points(geometry, side)
    y_w, roll, z_w = (
        trace.data[n][rows, None] if n != "y_w" else trace.y_w[rows, None] for n in ("y_w", "roll", "z_w")
    )
    Y, Z = wheelset_to_track(Yp[None, :], Zp[None, :], y_w, roll, z_w)
    yr, zr = geometry.rail_placement(side).to_rail(Y, Z)
    return q, yr, zr


def cleared_range(y_range: tuple[float, float]) -> tuple[float, float]:
    """Wheelset positions whose wheels the splice keeps clear: the design range ``y_range`` and :data:`RESERVE`
    beyond each end [mm]."""
    return y_range[0] - RESERVE, y_range[1] + RESERVE


def wheel_envelope(
    trace: DesignTrace,
    side: Side,
    geometry: DesignGeometry,
    y: np.ndarray,
    y_range: tuple[float, float] | None = None,
) -> np.ndarray:
    """Lowest wheel surface over the traced poses in ``y_range`` at rail positions ``y``, rail frame [mm].

    ``inf`` off the wheels; ``y_range`` [mm], default every traced pose. On
    the band this is the designed rail itself (a rail is the envelope of its
    wheel's positions); beyond the band, the surfaces of the extreme poses:
    the highest rail that no wheel position of ``y_range`` cuts into. Each
    pose maps the wheel profile ``(q, w(q))`` affinely into the rail frame;
    the wheel point above each ``y`` is found by Newton's method on that map
    and the profile's spline (exact to the spline, so the envelope is smooth).
    """
    wheel = geometry.wheel(side)
    probe = np.linspace(wheel.y_min, wheel.y_max, 4001)
    tip = float(probe[int(np.argmax(wheel.height(probe)))])
    wp, rp = geometry.wheel_placement(side), geometry.rail_placement(side)
    rows = _rows(trace, y_range)
    n = rows.size
    y_w, roll, z_w = trace.y_w[rows, None], trace.roll[rows, None], trace.z_w[rows, None]

    def to_rail(q, w):
        Yp, Zp = wp.to_wheelset(q, w)
        return rp.to_rail(*wheelset_to_track(Yp, Zp, y_w, roll, z_w))

    zero, one = np.zeros((n, 1)), np.ones((n, 1))
    b1, b2 = to_rail(zero, zero)
    a11, a21 = (v - b for v, b in zip(to_rail(one, zero), (b1, b2), strict=True))
    a12, a22 = (v - b for v, b in zip(to_rail(zero, one), (b1, b2), strict=True))
    q = np.clip((y[None, :] - b1) / a11, wheel.y_min, tip)
    for _ in range(4):
        f = a11 * q + a12 * wheel.height(q) + b1 - y[None, :]
        q = np.clip(q - f / (a11 + a12 * wheel.slope(q)), wheel.y_min, tip)
    w = wheel.height(q)
    zr = a21 * q + a22 * w + b2
    hit = np.abs(a11 * q + a12 * w + b1 - y[None, :]) < 1e-6
    return np.min(np.where(hit, zr, np.inf), axis=0)


def _rope(z0: float, s0: float, ceiling: np.ndarray, h: float, bend: float = 0.0) -> np.ndarray:
    """Highest curve from ``z0`` with slope ``s0`` that bends down (by at least ``bend`` [1/mm]) under ``ceiling``.

    ``e[k+1] = min(e[k] + s h, ceiling[k+1])``, ``s <- min(s - bend h, (e[k+1] - e[k]) / h)``: the slope
    never increases, so the curve is concave (a convex rail head), it touches the ceiling wherever a
    concave curve can, and its ``z''`` is at most ``-bend`` (a crown of radius <= 1/bend where the
    ceiling would let it be flatter).
    """
    e = np.empty(ceiling.size + 1)
    e[0], s = z0, s0
    for k, c in enumerate(ceiling):
        e[k + 1] = min(e[k] + s * h, c)
        s = min(s - bend * h, (e[k + 1] - e[k]) / h)
    return e[1:]


def _ramp(t: np.ndarray) -> np.ndarray:
    """Cubic smoothstep ``3t^2 - 2t^3`` on ``[0, 1]`` (1 beyond): zero value and slope at 0, curvature 6.

    The nonzero curvature at 0 makes the rail curve away from the extreme wheel position right at the
    band end (relative curvature ``6 clear / L^2`` there), so that contact stays non-conformal.
    """
    t = np.clip(t, 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def _longest_ramps(trace: DesignTrace, side: Side, clear: float, bend: float) -> dict:
    """Per end, the longest clearance ramp that leaves the extreme wheel at least as fast as the band does [mm].

    The ramp's clearance ``clear * _ramp(d / L)`` gives the rail a relative curvature ``6 clear / L^2`` to the
    extreme wheel pose at the band end; it must not fall below the band's own ``kappa_rel`` there (nor below
    ``bend``), or the loaded patch of the last positions spreads beyond the band: ``L <= sqrt(6 clear / kappa)``.
    """
    u, k = trace.data[f"y_rail_{side}"], trace.data[f"kappa_rel_{side}"]
    out = {}
    for end, i in (("field", int(np.argmin(u))), ("gauge", int(np.argmax(u)))):
        kappa = max(float(k[i]) if np.isfinite(k[i]) else 0.0, bend)
        out[end] = float(np.sqrt(6.0 * clear / kappa)) if kappa > 0.0 else np.inf
    return out


def rounding_radius(trace: DesignTrace, side: Side) -> float:
    """Radius to which the spliced rail's convex corners are rounded [mm].

    ``ROUND_FRACTION`` times the sharpest radius ``1 / max |κ_r|`` of the traced band, or of a new head's
    gauge corner (``HEAD_CORNER_RADIUS``) if that is sharper: no corner beyond the band is sharper than the
    band's own gauge corner (which the wheels' loaded patches already cover), and neither the band nor the
    stock's own arcs are touched (a larger radius would also reach down the gauge face to the gauge point).
    Against a concave wheel throat of radius ``R_t`` the traced corner is already sharper than ``R_t``
    (docs/inverse_design.md §11), so the rounding is too: the contact stays non-conformal.
    """
    k = np.abs(trace.data[f"kappa_rail_{side}"])
    k = k[np.isfinite(k)]
    sharpest = 1.0 / float(np.max(k)) if k.size and np.max(k) > 0.0 else np.inf
    return float(ROUND_FRACTION * min(sharpest, HEAD_CORNER_RADIUS))


def _candidates(lengths: tuple[float, ...], longest: float) -> list[float]:
    """The ramp lengths of ``lengths`` below ``longest``, and ``longest`` itself when within their range [mm]."""
    below = [v for v in lengths if v < longest]
    if lengths[0] <= longest <= lengths[-1]:
        below.append(longest)
    return below or list(lengths[:1])


def _build(
    u,
    z,
    stock: Profile,
    envelope: np.ndarray,
    yy: np.ndarray,
    ramps: tuple[float, float],
    clear: float,
    bend: float,
    radius: float | None = None,
):
    """New rail on ``yy``: the band; beyond it the highest concave curve under the lowered wheel envelope; the stock;
    then every convex corner sharper than ``radius`` rounded to it (:func:`rpo.design.rounding.open_head`).

    ``ramps`` = (field, gauge) lengths over which the clearance under the wheel envelope grows from 0 to
    ``clear`` (:func:`_ramp`) [mm]; ``radius`` [mm], ``None``: no rounding.
    """
    band = CubicSpline(u, z)
    ua, ub = float(u[0]), float(u[-1])
    f = stock.height(yy)
    ceiling = np.where(np.isfinite(envelope), envelope, f + 1.0)
    E = np.empty_like(yy)
    mid = (yy >= ua) & (yy <= ub)
    if not mid.any():
        msg = f"the designed band [{ua:.3f}, {ub:.3f}] mm holds no point of the {SPLICE_STEP} mm splice grid"
        raise SolveError("splice", msg)
    E[mid] = band(yy[mid])
    hi, lo = yy > ub, yy < ua
    # each rope starts at the band's last grid point, one full step before its first own point (a start at the
    # band end itself, a fraction of a step before the grid, would shift the rope by that fraction: a step)
    a, b = yy[mid][[0, -1]]
    c_hi = ceiling[hi] - clear * _ramp((yy[hi] - ub) / ramps[1])
    E[hi] = _rope(float(band(b)), float(band(b, 1)), c_hi, SPLICE_STEP, bend)
    c_lo = (ceiling[lo] - clear * _ramp((ua - yy[lo]) / ramps[0]))[::-1]
    E[lo] = _rope(float(band(a)), -float(band(a, 1)), c_lo, SPLICE_STEP, bend)[::-1]
    znew = _smooth_min(E, f)
    if not np.all(np.isfinite(znew)):
        k = int(np.argmin(np.isfinite(znew)))
        msg = f"the spliced rail is not finite at y = {yy[k]:.2f} mm (band [{ua:.2f}, {ub:.2f}] mm)"
        raise SolveError("splice", msg)
    if radius is not None:
        znew = open_head(yy, znew, CubicSpline(yy, znew)(yy, 1), radius)
    return znew, f


def second_contacts(
    trace: DesignTrace,
    side: Side,
    rail: Profile,
    geometry: DesignGeometry,
    y_range: tuple[float, float] | None = None,
    gap_tolerance: float = 0.01,
    stride: int = 1,
) -> list[SecondContact]:
    """Wheel points that come within ``gap_tolerance`` of ``rail`` away from the designed contact.

    For every traced wheelset pose (``y_w``, roll, ``z_w``) in ``y_range`` the
    vertical gap (rail frame) between the wheel, sampled every 0.1 mm from its
    field end to its flange tip, and ``rail`` is computed; its local minima
    farther than the forward solver's ``MIN_SEPARATION`` (1 mm on the wheel)
    from the designed contact point and closer than ``gap_tolerance`` are
    second contacts (negative gap: the wheel would cut into the rail).

    Returns
    -------
    list of SecondContact
        At most the closest one per pose.
    """
    rows = _rows(trace, y_range)[::stride]
    q, yr, zr = _wheel_in_rail_frame(trace, side, geometry, rows)
    on = (yr > rail.y_min) & (yr < rail.y_max)
    gap = np.where(on, zr - rail.height(np.clip(yr, rail.y_min, rail.y_max)), np.inf)
    gp = np.pad(gap, ((0, 0), (1, 1)), constant_values=np.inf)
    is_min = (gp[:, 1:-1] <= gp[:, :-2]) & (gp[:, 1:-1] <= gp[:, 2:]) & (gap < gap_tolerance)
    is_min &= np.abs(q[None, :] - trace.data[f"y_wheel_{side}"][rows, None]) > MIN_SEPARATION
    found = []
    for r in np.nonzero(is_min.any(axis=1))[0]:
        j = int(np.argmin(np.where(is_min[r], gap[r], np.inf)))
        found.append(SecondContact(float(trace.y_w[rows[r]]), side, float(yr[r, j]), float(q[j]), float(gap[r, j])))
    return found


def splice_rail(
    trace: DesignTrace,
    side: Side,
    stock: Profile,
    geometry: DesignGeometry,
    transition: float | None = None,
    name: str | None = None,
    y_range: tuple[float, float] | None = None,
    gap_tolerance: float = 0.01,
    max_removal: float | None = None,
    bend: float = 0.0,
) -> SplicedRail:
    """Join the designed segment of ``side`` to the stock rail (removal only), keeping the wheel clear.

    Parameters
    ----------
    trace : DesignTrace
        The design, already shifted vertically at least :data:`BLEND` under the stock.
    side : {"left", "right"}
    stock : Profile
        The original rail (its frame is kept for the new rail).
    geometry : DesignGeometry
        Wheels and placements (for the wheel envelope and the clearance check).
    transition : float, optional
        Length of the clearance ramps beyond the band [mm]; default: chosen per end (:data:`TRANSITIONS`,
        at most :func:`_longest_ramps`).
    name : str, optional
        Name of the new profile.
    y_range : (float, float), optional
        Design range [mm]: the wheels of its poses and of the poses up to :data:`RESERVE` beyond it are kept
        clear (:func:`cleared_range`), those of the design range are checked (:func:`second_contacts`);
        default the traced range (every traced pose kept clear).
    gap_tolerance : float
        Clearance required away from the designed contact [mm].
    max_removal : float, optional
        Removal depth limit [mm], reported in ``notes`` when broken.
    bend : float
        Least curvature ``-z''`` of the ground head beyond the band [1/mm] (e.g. 1/300: a wheel's
        straight tread running there meets at least an R300 crown, not a flat one).

    Returns
    -------
    SplicedRail

    Raises
    ------
    SolveError
        ``stage="splice"`` if the designed band leaves the stock profile or is too short.

    Notes
    -----
    Beyond the band the new rail follows the lowest wheel surface of the poses
    of ``y_range`` and :data:`RESERVE` beyond it (:func:`wheel_envelope`) lowered by a clearance growing from 0 to
    ``CLEARANCE_FACTOR`` gap tolerances over the ramp length (cubic smoothstep), joined to the
    stock by the smooth minimum: it removes metal only where a wheel of those
    positions would otherwise come within the clearance of the rail (the
    gauge face in front of the flange root, a field shoulder under the wheel's
    field side). Each end's ramp is at most the length that keeps the band end's
    relative curvature (:func:`_longest_ramps`); among the lengths of :data:`TRANSITIONS`
    below it and that length itself, the one with the fewest second contacts on that end,
    then the least concave ground width there, then the least removed area; when the best
    still has second contacts or concave parts, ``notes`` says why.
    """
    u, z, _ = trace.rail_points(side)
    keep = np.concatenate([[True], np.diff(u) > 1e-3])  # drop near-duplicate points
    u, z = u[keep], z[keep]
    if u.size < 6:
        raise SolveError("splice", f"the designed {side} band is only {u[-1] - u[0]:.3f} mm wide: nothing to splice")
    ua, ub = float(u[0]), float(u[-1])
    if ua <= stock.y_min or ub >= stock.y_max:
        raise SolveError(
            "splice",
            f"the designed {side} band [{ua:.2f}, {ub:.2f}] mm is not inside the stock rail "
            f"{stock.name!r} ([{stock.y_min:.2f}, {stock.y_max:.2f}] mm)",
        )
    yy = np.arange(stock.y_min, stock.y_max, SPLICE_STEP)
    envelope = np.full(yy.shape, np.inf)  # the band itself is the design
    beyond = (yy < ua) | (yy > ub)
    cleared = None if y_range is None else cleared_range(y_range)
    envelope[beyond] = wheel_envelope(trace, side, geometry, yy[beyond], cleared)
    clear = CLEARANCE_FACTOR * gap_tolerance
    radius = rounding_radius(trace, side)

    def assess(ramps: tuple[float, float], end: str):
        znew, f = _build(u, z, stock, envelope, yy, ramps, clear, bend, radius)
        g = f - znew
        where = yy < ua if end == "field" else yy > ub
        curv = _second_difference(znew, SPLICE_STEP)
        ground = np.nonzero(g > GROUND_DEPTH)[0]
        span = np.zeros_like(where)
        if ground.size:
            span[ground[0] : ground[-1] + 1] = True
        width = float(np.count_nonzero(span & where & (curv > CONCAVE_TOLERANCE)) * SPLICE_STEP)
        my, mz, _ = _merge(stock, yy, znew, g)
        found = second_contacts(trace, side, stock.with_points(my, mz), geometry, y_range, gap_tolerance, stride=2)
        found = [c for c in found if (c.y_rail < ua if end == "field" else c.y_rail > ub)]
        return (len(found), width, float(np.trapezoid(np.maximum(g, 0.0), yy))), found

    lengths = TRANSITIONS if transition is None else (transition,)
    longest = _longest_ramps(trace, side, clear, bend)
    chosen, notes = {"field": lengths[0], "gauge": lengths[0]}, []
    for end in ("field", "gauge"):
        best = None
        for L in _candidates(lengths, longest[end]):
            ramps = (L, chosen["gauge"]) if end == "field" else (chosen["field"], L)
            score, found = assess(ramps, end)
            if best is None or score < best[0]:
                best = (score, L, found)
        chosen[end] = best[1]
        if best[0][:2] != (0, 0.0):
            why = []
            if best[2]:
                why.append(f"{len(best[2])} wheel positions come close, e.g. the {best[2][0].describe()}")
            if best[0][1]:
                why.append(f"{best[0][1]:.2f} mm of the ground width there stays concave")
            notes.append(
                f"{side} rail, {end} side: no clearance ramp of {', '.join(f'{v:g}' for v in lengths)} mm "
                f"meets every requirement; kept {best[1]:g} mm: " + "; ".join(why)
            )
    znew, f = _build(u, z, stock, envelope, yy, (chosen["field"], chosen["gauge"]), clear, bend, radius)
    g = f - znew
    ally, allz, changed = _merge(stock, yy, znew, g)
    profile = stock.with_points(
        ally,
        allz,
        name=name or f"{stock.name} designed ({side})",
        source=f"rpo.design: inverse design from ΔR* spliced into {stock.name!r}",
    )
    a, b = (np.nonzero(changed)[0][[0, -1]]) if changed.any() else (0, yy.size - 1)
    ys = yy[a : b + 1]
    removal = normal_removal(ys, profile.height(ys), profile.slope(ys), stock)
    curv = _second_difference(profile.height(ys), SPLICE_STEP)
    ground = np.nonzero(removal > GROUND_DEPTH)[0]
    gspan = (float(ys[ground[0]]), float(ys[ground[-1]])) if ground.size else (ua, ub)
    inside = (ys >= gspan[0]) & (ys <= gspan[1])
    concave = ys[inside & (curv > CONCAVE_TOLERANCE)]
    if max_removal is not None and removal.max() > max_removal:
        k = int(np.argmax(removal))
        notes.append(
            f"{side} rail: removal {removal[k]:.3f} mm at y = {ys[k]:.2f} mm exceeds the limit "
            f"grinding.max_removal = {max_removal} mm"
        )
    return SplicedRail(
        side,
        profile,
        ys,
        removal,
        (ua, ub),
        (max(ua - gspan[0], 0.0), max(gspan[1] - ub, 0.0)),
        concave,
        dict(chosen),
        gspan,
        float(concave.size * SPLICE_STEP),
        tuple(notes),
    )


def _second_difference(z: np.ndarray, h: float) -> np.ndarray:
    """``z''`` of uniform samples by central second differences (0 at the ends) [1/mm]."""
    d = np.zeros_like(z)
    d[1:-1] = (z[2:] - 2.0 * z[1:-1] + z[:-2]) / (h * h)
    return d


def _merge(stock: Profile, yy: np.ndarray, znew: np.ndarray, g: np.ndarray):
    """The stock's own points where nothing is removed, the grid where the rail changes."""
    changed = g > 1e-9
    if not changed.any():
        return stock.y, stock.z, changed
    a, b = np.nonzero(changed)[0][[0, -1]]
    a, b = max(a - 1, 0), min(b + 1, yy.size - 1)
    outside = (stock.y < yy[a] - 0.5 * SPLICE_STEP) | (stock.y > yy[b] + 0.5 * SPLICE_STEP)
    ally = np.concatenate([stock.y[outside], yy[a : b + 1]])
    allz = np.concatenate([stock.z[outside], znew[a : b + 1]])
    order = np.argsort(ally)
    return ally[order], allz[order], changed
