"""Forward rigid wheel-rail contact: contact points, rolling radii and ΔR over a lateral sweep.

For each wheelset lateral displacement ``y_w`` (no yaw) the rigid wheelset is
rolled by ``roll`` and lowered until both wheels touch their rails without
penetration.  With the roll fixed, lowering the wheelset vertically, a wheel
first touches its rail where the vertical gap ``g(Y) = Z_wheel(Y) - Z_rail(Y)``
is least; at that point both curves have a common tangent, so it is the exact
rigid contact point (the minimum-gap point).  The roll is the root of
``F(roll) = g_left(roll) - g_right(roll)`` (both wheels touch at the same
height), found by Newton's method with the exact derivative given by the
envelope theorem, ``dg/droll = (Y - y_w) + Z_rail'(Y) * Z^0`` at the minimiser
(``Z^0`` the wheel point's height before the vertical translation).

All positions of a sweep are solved together (numpy arrays of shape
``(n_positions, n_points)``): a coarse pass over the whole wheel locates every
local minimum of the gap, then each candidate is refined on a fine window and
by parabolic interpolation.  Secondary contact points — other local minima
whose gap is within ``gap_tolerance`` of the minimum — are reported as
multi-point contact.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from functools import lru_cache
from typing import Literal

import numpy as np
import pandas as pd

from rpo.contact.pair import WheelPlacement, WheelRailPair, wheelset_to_track
from rpo.errors import ContactError
from rpo.profiles.profile import Profile, Side
from rpo.track import SIDES, RailPlacement, side_sign

__all__ = [
    "ContactPoints",
    "ContactTable",
    "RollModel",
    "candidate_points",
    "contact_sweep",
    "default_y_w",
    "contact_jumps",
]

RollModel = Literal["rigid", "none"]

#: resolution of the rail height table in the track frame [mm]
RAIL_STEP = 0.005
#: wheel sampling of the global (coarse) pass [mm]
COARSE_STEP = 0.4
#: wheel sampling of the refinement windows [mm]
FINE_STEP = 0.005
#: surfaces steeper than this (|dZ/dY|, i.e. 80 deg) are not reachable by a wheel and are cut off
MAX_SLOPE = float(np.tan(np.radians(80.0)))
#: at most this many contact points per wheel are kept
MAX_POINTS = 4
#: when the roll iteration does not settle, the sweep is searched again with a coarse pass this many
#: times finer (0.05 mm): the fallback for gap valleys narrower than COARSE_STEP
DENSE_FACTOR = 8
#: two contact points closer than this on the wheel [mm] are one contact
MIN_SEPARATION = 1.0
#: both wheels touch when their least gaps differ by less than this [mm] (the refined minimum itself is
#: resolved to ~1e-8 mm by the parabola on the 0.005 mm samples, so a tighter test only adds iterations)
ROLL_TOLERANCE = 1.0e-8
#: a roll bracket narrower than this [rad] fixes the roll (F changes by < 1e-9 mm across it) ...
ROLL_RESOLUTION = 1.0e-12
#: ... and a residual |F| below this [mm] there is the jump of the refined minimum at a rail corner (the
#: parabola through three 0.005 mm samples of a V-shaped gap misses its tip by up to FINE_STEP * Δslope / 8,
#: 0.005 * 2 tan(80 deg) / 8 = 7e-3 mm for the steepest corner kept), not a missed contact region
CORNER_JUMP = 1.0e-2
#: bisection steps for the positions the safeguarded Newton/secant iteration leaves bracketed but open: next
#: to a small step of F (a rail corner) secant steps close the bracket only linearly, one end staying put
#: (measured: a blade's gauge corner, F stepping by 1e-5 mm, the bracket still ~1e-9 rad wide after 30
#: iterations); 60 halvings close any bracket of the sweep's roll range (< 0.1 rad) below ROLL_RESOLUTION
BISECTIONS = 60
_FAR = 1.0e3  # gap assigned where the wheel is outside the rail [mm]


def default_y_w() -> np.ndarray:
    """The default sweep: ``y_w`` from -12 to +12 mm in steps of 0.1 mm (241 positions) [mm]."""
    return np.round(np.linspace(-12.0, 12.0, 241), 10)


@dataclass(frozen=True)
class ContactPoints:
    """All contact points of one wheel over a sweep, NaN-padded, column 0 the main point.

    Arrays have shape ``(n_positions, MAX_POINTS)``.  ``y_rail, z_rail``: point
    in the rail profile frame [mm]; ``y_wheel``: point in the wheel profile
    frame [mm]; ``r``: rolling radius [mm]; ``gamma``: contact angle [rad];
    ``gap``: undeformed separation at that point when the main point touches
    [mm] (0 for column 0).
    """

    y_rail: np.ndarray
    z_rail: np.ndarray
    y_wheel: np.ndarray
    r: np.ndarray
    gamma: np.ndarray
    gap: np.ndarray

    @property
    def count(self) -> np.ndarray:
        """Number of contact points per position."""
        return np.sum(np.isfinite(self.y_wheel), axis=1)


@dataclass(frozen=True)
class ContactTable:
    """Result of a forward contact sweep (one entry per ``y_w``); names as in ``docs/conventions.md``."""

    y_w: np.ndarray
    roll: np.ndarray
    dz: np.ndarray
    r_left: np.ndarray
    r_right: np.ndarray
    delta_r: np.ndarray
    y_rail_left: np.ndarray
    z_rail_left: np.ndarray
    y_rail_right: np.ndarray
    z_rail_right: np.ndarray
    y_wheel_left: np.ndarray
    y_wheel_right: np.ndarray
    gamma_left: np.ndarray
    gamma_right: np.ndarray
    n_contact_left: np.ndarray
    n_contact_right: np.ndarray
    z_w: np.ndarray = field(repr=False)
    pair: WheelRailPair = field(repr=False)
    points_left: ContactPoints = field(repr=False)
    points_right: ContactPoints = field(repr=False)

    #: the CSV columns, in order
    COLUMNS = (
        "y_w",
        "roll",
        "dz",
        "r_left",
        "r_right",
        "delta_r",
        "y_rail_left",
        "z_rail_left",
        "y_rail_right",
        "z_rail_right",
        "y_wheel_left",
        "y_wheel_right",
        "gamma_left",
        "gamma_right",
        "n_contact_left",
        "n_contact_right",
    )

    def points(self, side: Side) -> ContactPoints:
        """All contact points of the wheel on ``side``."""
        return self.points_left if side == "left" else self.points_right

    def to_dataframe(self) -> pd.DataFrame:
        """The table as a DataFrame with the documented columns (mm, rad)."""
        return pd.DataFrame({name: getattr(self, name) for name in self.COLUMNS})

    def jumps(self, threshold: float = 1.0) -> pd.DataFrame:
        """Contact jumps (see :func:`contact_jumps`)."""
        return contact_jumps(self, threshold)

    def max_jump(self, y_end: float | None = None) -> float:
        """Largest move of a rail contact point between neighbouring positions inside ``|y_w| <= y_end`` (the
        whole sweep when None) [mm]; 0 with fewer than two positions there."""
        inside = np.ones(self.y_w.shape, bool) if y_end is None else np.abs(self.y_w) <= y_end + 1e-9
        both = inside[1:] & inside[:-1]
        moves = [np.abs(np.diff(getattr(self, f"y_rail_{s}")))[both] for s in SIDES]
        return float(max(np.max(m) if m.size else 0.0 for m in moves))


# -- rail and wheel tables ----------------------------------------------------------------------------


@dataclass(frozen=True)
class _RailTable:
    """Rail height ``Z(Y)`` in the track frame on a uniform grid, padded with ``-_FAR`` off the rail."""

    Y0: float
    step: float
    Z: np.ndarray
    placement: RailPlacement

    def _index(self, Y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        u = (Y - self.Y0) * (1.0 / self.step)
        i = u.astype(np.intp)
        np.maximum(i, 0, out=i)  # np.clip's Python overhead is most of the cost of these small arrays
        np.minimum(i, self.Z.size - 2, out=i)
        return i, u - i

    def height(self, Y: np.ndarray) -> np.ndarray:
        i, t = self._index(Y)
        z = self.Z[i]
        z += (self.Z[i + 1] - z) * t
        return z

    def slope(self, Y: np.ndarray) -> np.ndarray:
        i, _ = self._index(Y)
        return (self.Z[i + 1] - self.Z[i]) / self.step


def _rail_table(pair: WheelRailPair, side: Side) -> _RailTable:
    return _placed_rail_table(pair.rail(side), pair.rail_placement(side), side)


@lru_cache(maxsize=8)
def _placed_rail_table(rail: Profile, pl: RailPlacement, side: Side) -> _RailTable:
    # cached: a wheel population, or a design's verifications, sweep many wheels over the same placed rails
    y = np.arange(rail.y_min, rail.y_max, RAIL_STEP / 4)
    Y, Z = pl.to_track(y, rail.height(y))
    if side_sign(side) > 0:  # left: Y decreases with y
        Y, Z = Y[::-1], Z[::-1]
    dZ = np.diff(Z) / np.diff(Y)
    ok = (np.diff(Y) > 0) & (np.abs(dZ) < MAX_SLOPE)
    # keep the longest run of usable segments (the rail head)
    edges = np.diff(np.concatenate(([0], ok.astype(np.int8), [0])))
    starts, ends = np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0]
    if starts.size == 0:
        raise ContactError(f"rail {rail.name!r} ({side}): no part of the profile is reachable by a wheel")
    k = int(np.argmax(ends - starts))
    Y, Z = Y[starts[k] : ends[k] + 1], Z[starts[k] : ends[k] + 1]
    grid = np.arange(Y[0], Y[-1], RAIL_STEP)
    table = np.concatenate(([-_FAR, -_FAR], np.interp(grid, Y, Z), [-_FAR, -_FAR]))
    return _RailTable(float(grid[0] - 2 * RAIL_STEP), RAIL_STEP, table, pl)


@dataclass(frozen=True)
class _Side:
    """Everything the solver needs for one side: the rail table and the wheel sampled finely.

    The wheel is sampled from its field end to its flange tip (the part that
    can touch the rail) every ``FINE_STEP``; the coarse pass uses every
    ``stride``-th sample.
    """

    side: Side
    rail: _RailTable
    y: np.ndarray  # wheel-frame lateral coordinate of the samples
    Yp: np.ndarray  # samples in the wheelset frame
    Zp: np.ndarray
    stride: int


def _side(pair: WheelRailPair, side: Side) -> _Side:
    y, Yp, Zp = _wheel_samples(pair.wheel(side), pair.wheel_placement(side))
    return _Side(side, _rail_table(pair, side), y, Yp, Zp, int(round(COARSE_STEP / FINE_STEP)))


@lru_cache(maxsize=8)
def _wheel_samples(wheel: Profile, placement: WheelPlacement) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The wheel from its field end to its flange tip every ``FINE_STEP``: wheel-frame ``y`` and the samples
    in the wheelset frame (read-only; cached: the stations of a switch panel, or a rail population, sweep
    the same wheel)."""
    probe = np.linspace(wheel.y_min, wheel.y_max, 4001)
    tip = float(probe[int(np.argmax(wheel.height(probe)))])
    n = int(np.floor((tip - wheel.y_min) / FINE_STEP)) + 1
    y = wheel.y_min + FINE_STEP * np.arange(n)
    Yp, Zp = placement.to_wheelset(y, wheel.height(y))
    for a in (y, Yp, Zp):
        a.setflags(write=False)
    return y, Yp, Zp


# -- the solver ----------------------------------------------------------------------------------------


def _gap(s: _Side, Yp, Zp, y_w, roll):
    """Vertical gap (with ``z_w = 0``) of wheel points ``(Yp, Zp)`` above the rail, and their track ``Y`` [mm]."""
    c, sn = np.cos(roll), np.sin(roll)
    Y = Yp * c - Zp * sn + y_w
    Z0 = Yp * sn + Zp * c
    return Z0 - s.rail.height(Y), Y, Z0


#: refinement windows: (half width in samples, stride in samples), coarse to fine
_LEVELS = ((int(round(COARSE_STEP / FINE_STEP)), 8), (8, 1))


def _refine(
    s: _Side, centre: np.ndarray, y_w: np.ndarray, roll: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Refine gap minima near sample indices ``centre`` (n, k); returns (least gap, wheel coordinate, index).

    Two nested windows (the coarse spacing, then the fine spacing), then a
    parabola through the three fine samples around the least one (error
    O(FINE_STEP^3) on a smooth gap).
    """
    last = s.y.size - 1
    idx = centre
    yw, rl = y_w[:, None, None], roll[:, None, None]
    for half, stride in _LEVELS:
        offs = np.arange(-half, half + 1, stride)
        ii = np.minimum(np.maximum(idx[..., None] + offs, 0), last)
        g, _, _ = _gap(s, s.Yp[ii], s.Zp[ii], yw, rl)
        idx = np.take_along_axis(ii, np.argmin(g, axis=-1)[..., None], axis=-1)[..., 0]
    i0 = np.minimum(np.maximum(idx, 1), last - 1)
    trio = i0[..., None] + np.array([-1, 0, 1])
    g, _, _ = _gap(s, s.Yp[trio], s.Zp[trio], yw, rl)
    gm, g0, gp = g[..., 0], g[..., 1], g[..., 2]
    den = gm - 2.0 * g0 + gp
    t = np.minimum(np.maximum(0.5 * (gm - gp) / np.where(den > 1e-14, den, np.inf), -1.0), 1.0)
    return g0 - 0.25 * (gm - gp) * t, s.y[i0] + t * FINE_STEP, idx


def _candidates(s: _Side, y_w: np.ndarray, roll: np.ndarray, tolerance: float) -> np.ndarray:
    """Sample indices of the coarse local minima of the gap worth refining, shape (n, MAX_POINTS), -1 padded.

    Column 0 is the least coarse gap.
    """
    Yp, Zp = s.Yp[:: s.stride], s.Zp[:: s.stride]
    g, _, _ = _gap(s, Yp[None, :], Zp[None, :], y_w[:, None], roll[:, None])
    gmin = np.min(g, axis=1)
    if np.any(gmin > 0.5 * _FAR):
        raise ContactError(
            f"{s.side} wheel does not overlap its rail at y_w = {y_w[gmin > 0.5 * _FAR][0]:.3f} mm "
            f"(wheel or rail profile too narrow, or a wrong placement/gauge)"
        )
    pad = np.full((g.shape[0], 1), np.inf)
    gp = np.concatenate([pad, g, pad], axis=1)
    is_min = (gp[:, 1:-1] <= gp[:, :-2]) & (gp[:, 1:-1] <= gp[:, 2:])
    # margin: a coarse local minimum overestimates the true one by up to ~COARSE_STEP^2 * kappa / 8
    score = np.where(is_min & (g <= gmin[:, None] + tolerance + 0.01), g, np.inf)
    rows = np.arange(g.shape[0])
    out = np.full((g.shape[0], MAX_POINTS), -1, dtype=np.intp)
    for k in range(MAX_POINTS):  # the few smallest scores, by repeated argmin (cheaper than a partition)
        j = np.argmin(score, axis=1)
        ok = np.isfinite(score[rows, j])
        if not ok.any():
            break
        out[:, k] = np.where(ok, j * s.stride, -1)
        score[rows, j] = np.inf
    return out


def _best(s: _Side, cand: np.ndarray, y_w: np.ndarray, roll: np.ndarray):
    """Refine all candidates (-1 = none); the least refined gap and its wheel coordinate, plus all of them."""
    valid = cand >= 0
    r, j = np.nonzero(valid)  # only the candidates that exist (most rows have one of MAX_POINTS)
    g, yb = np.full(cand.shape, np.inf), np.full(cand.shape, np.nan)
    gr, yr, _ = _refine(s, cand[r, j][:, None], y_w[r], roll[r])
    g[r, j], yb[r, j] = gr[:, 0], yr[:, 0]
    k = np.argmin(g, axis=1)
    rows = np.arange(y_w.size)
    return g[rows, k], yb[rows, k], g, yb


def _droll(s: _Side, pair: WheelRailPair, y_wheel: np.ndarray, y_w: np.ndarray, roll: np.ndarray) -> np.ndarray:
    """Envelope-theorem derivative d(min gap)/d(roll) at the contact point [mm/rad]."""
    wheel = pair.wheel(s.side)
    Yp, Zp = pair.wheel_placement(s.side).to_wheelset(y_wheel, wheel.height(y_wheel))
    _, Y, Z0 = _gap(s, Yp, Zp, y_w, roll)
    return (Y - y_w) + s.rail.slope(Y) * Z0


def contact_sweep(
    pair: WheelRailPair,
    y_w: np.ndarray | None = None,
    gap_tolerance: float = 0.01,
    roll: RollModel = "rigid",
    max_iterations: int = 30,
    roll_guess: np.ndarray | None = None,
) -> ContactTable:
    """Rigid contact of a wheelset on its track for each lateral displacement ``y_w``.

    Parameters
    ----------
    pair : WheelRailPair
        Profiles and placement.
    y_w : array_like, optional
        Lateral displacements [mm], positive toward the left rail; default
        :func:`default_y_w`.
    gap_tolerance : float
        A local minimum of the gap within this distance of the least gap is a
        secondary contact point (multi-point contact) [mm]. Default 0.01 mm,
        about a tenth of the elastic approach under a 50 kN wheel load.
    roll : {"rigid", "none"}
        ``"rigid"`` (default): the rigid wheelset rolls about its centre until
        both wheels touch (exact rigid kinematics; the roll moves both contacts
        laterally by about ``r0 * roll``).  ``"none"``: no roll, each wheel is
        lowered onto its rail on its own — the simplification behind the EN
        15302 reference Δr functions, which a no-roll search reproduces (see
        ``tests/test_en15302.py``); ``dz`` is then the mean of the two wheels.
    max_iterations : int
        Newton iterations on the roll angle.
    roll_guess : array_like, optional
        Rolls [rad] at ``y_w`` that start the iteration (e.g. a neighbouring station's along a switch panel);
        default: solved first on every 8th position.  The result is the same root, to the iteration's
        tolerance.

    Returns
    -------
    ContactTable

    Raises
    ------
    ContactError
        A wheel does not overlap its rail, or the roll iteration does not converge.
    """
    y_w = default_y_w() if y_w is None else np.atleast_1d(np.asarray(y_w, dtype=float))
    if y_w.size == 0 or not np.all(np.isfinite(y_w)):
        raise ContactError("y_w must be a non-empty array of finite displacements [mm]")
    has_zero = np.any(np.abs(y_w) < 1e-12)
    yw_all = y_w if has_zero else np.append(y_w, 0.0)

    if roll not in ("rigid", "none"):
        raise ContactError(f"roll model must be 'rigid' or 'none', got {roll!r}")
    sides = {sd: _side(pair, sd) for sd in SIDES}
    if roll == "rigid":
        try:
            guess = None
            if roll_guess is not None:
                guess = np.asarray(roll_guess, dtype=float)
                guess = guess if has_zero else np.append(guess, 0.0)
            phi, res = _solve_roll(pair, sides, yw_all, gap_tolerance, max_iterations, guess)
        except _RollNotConverged:
            # a gap valley narrower than the coarse pass (a sharp designed gauge corner at a steep contact
            # angle) makes the least gap jump as the roll changes: search every position again with a
            # coarse pass DENSE_FACTOR times finer, so that every valley is seen
            sides = {sd: replace(s, stride=max(s.stride // DENSE_FACTOR, 1)) for sd, s in sides.items()}
            phi, res = _solve_roll(pair, sides, yw_all, gap_tolerance, max_iterations)
    else:
        phi = np.zeros_like(yw_all)
        res = {sd: _best(sides[sd], _candidates(sides[sd], yw_all, phi, gap_tolerance), yw_all, phi) for sd in SIDES}
    lift = {sd: -res[sd][0] for sd in SIDES}  # height of the wheelset centre that makes each wheel touch
    z_w = 0.5 * (lift["left"] + lift["right"])
    pts = {sd: _points(pair, sides[sd], res[sd], yw_all, phi, lift[sd], gap_tolerance) for sd in SIDES}
    roll = phi
    z0 = float(z_w[np.argmin(np.abs(yw_all))]) if has_zero else float(z_w[-1])
    n = y_w.size
    pl, pr = pts["left"], pts["right"]
    cut = lambda a: a[:n]  # noqa: E731
    return ContactTable(
        y_w=y_w.copy(),
        roll=cut(roll),
        dz=cut(z_w) - z0,
        r_left=cut(pl.r[:, 0]),
        r_right=cut(pr.r[:, 0]),
        delta_r=cut(pl.r[:, 0] - pr.r[:, 0]),
        y_rail_left=cut(pl.y_rail[:, 0]),
        z_rail_left=cut(pl.z_rail[:, 0]),
        y_rail_right=cut(pr.y_rail[:, 0]),
        z_rail_right=cut(pr.z_rail[:, 0]),
        y_wheel_left=cut(pl.y_wheel[:, 0]),
        y_wheel_right=cut(pr.y_wheel[:, 0]),
        gamma_left=cut(pl.gamma[:, 0]),
        gamma_right=cut(pr.gamma[:, 0]),
        n_contact_left=cut(pl.count),
        n_contact_right=cut(pr.count),
        z_w=cut(z_w),
        pair=pair,
        points_left=ContactPoints(*(cut(getattr(pl, f.name)) for f in fields(ContactPoints))),
        points_right=ContactPoints(*(cut(getattr(pr, f.name)) for f in fields(ContactPoints))),
    )


class _RollNotConverged(ContactError):
    """The roll iteration did not settle (the least gap jumps between valleys)."""


def _solve_roll(
    pair: WheelRailPair,
    sides: dict,
    y_w: np.ndarray,
    tolerance: float,
    max_iterations: int,
    guess: np.ndarray | None = None,
) -> tuple[np.ndarray, dict]:
    """Roll angle at which both wheels touch: the root of ``F = g_left - g_right`` [rad], and each side's
    :func:`_best` result there (the last iterate's, which is the converged roll's).

    Each iteration takes the global least gap of each wheel (coarse pass over
    the whole wheel, then refinement), so the contact may move freely along
    the profile or jump between regions.  ``F`` is continuous and increasing
    in the roll (its slope is about the contact-point spacing, ~1500 mm), so
    Newton steps (secant steps once the iterates straddle the root) are
    safeguarded by a bracket and fall back to bisection.
    Only positions not yet converged are iterated; a long sweep is first
    solved on every 8th position, whose rolls (interpolated) start the rest,
    unless a ``guess`` starts them.
    Where ``F`` steps over zero (a wheel on a rail corner, see ``CORNER_JUMP``)
    the bisection closes the bracket on the step and the roll is taken there;
    positions still open after ``max_iterations`` but bracketed are bisected
    (``BISECTIONS``).
    """
    roll = np.zeros_like(y_w) if guess is None else guess.copy()
    if guess is None and y_w.size > 24:
        sub = np.unique(np.concatenate([np.arange(0, y_w.size, 8), [y_w.size - 1]]))
        order = np.argsort(y_w[sub])
        first, _ = _solve_roll(pair, sides, y_w[sub], tolerance, max_iterations)
        roll = np.interp(y_w, y_w[sub][order], first[order])
    lo = np.full_like(y_w, -np.inf)
    hi = np.full_like(y_w, np.inf)
    last_r = np.full_like(y_w, np.nan)  # previous iterate and its F (secant slope)
    last_F = np.full_like(y_w, np.nan)
    active = np.arange(y_w.size)
    n = y_w.size
    kept = {sd: (np.empty(n), np.empty(n), np.empty((n, MAX_POINTS)), np.empty((n, MAX_POINTS))) for sd in SIDES}

    def keep(res: dict, done: np.ndarray) -> None:
        for sd in SIDES:
            for whole, part in zip(kept[sd], res[sd], strict=True):
                whole[active[done]] = part[done]

    for _ in range(max_iterations):
        yw, rl = y_w[active], roll[active]
        res = {sd: _best(sides[sd], _candidates(sides[sd], yw, rl, tolerance), yw, rl) for sd in SIDES}
        F = res["left"][0] - res["right"][0]
        dF = _droll(sides["left"], pair, res["left"][1], yw, rl) - _droll(sides["right"], pair, res["right"][1], yw, rl)
        # where a wheel touches a rail corner (a kink of the rail table) the minimiser is pinned to the kink
        # and the envelope-theorem slope is one-sided (measured 172 against a true 280 mm/rad for a flange on
        # a blade's gauge corner: Newton then converges only linearly); the secant through the previous
        # iterate, once it lies on the other side of the root, is right whatever the local shape
        sec = (F - last_F[active]) / (rl - last_r[active])
        use = np.isfinite(sec) & (sec > 0) & (F * last_F[active] < 0)
        dF = np.where(use, sec, dF)
        last_r[active], last_F[active] = rl, F
        lo[active] = np.where(F < 0, np.maximum(lo[active], rl), lo[active])
        hi[active] = np.where(F > 0, np.minimum(hi[active], rl), hi[active])
        # a wheel on a rail corner (the planed edge of a switch blade, a designed gauge corner): the refined
        # least gap is continuous in the roll only to the parabola's error at the corner, so F may step over
        # zero; once the bracket has closed on the step the roll is found to ROLL_RESOLUTION
        closed = (hi[active] - lo[active] <= ROLL_RESOLUTION) & (np.abs(F) < CORNER_JUMP)
        done = (np.abs(F) < ROLL_TOLERANCE) | closed
        new = rl - F / dF
        a, b = lo[active], hi[active]
        bracketed = np.isfinite(a) & np.isfinite(b)
        outside = (new <= a) | (new >= b)
        mid = 0.5 * (np.where(bracketed, a, 0.0) + np.where(bracketed, b, 0.0))
        new = np.where(bracketed & outside, mid, new)
        roll[active] = np.where(done, rl, new)
        keep(res, done)
        active = active[~done]
        if active.size == 0:
            return roll, kept
    if np.all(np.isfinite(lo[active]) & np.isfinite(hi[active])):
        for _ in range(BISECTIONS):
            yw, rl = y_w[active], 0.5 * (lo[active] + hi[active])
            res = {sd: _best(sides[sd], _candidates(sides[sd], yw, rl, tolerance), yw, rl) for sd in SIDES}
            F = res["left"][0] - res["right"][0]
            lo[active] = np.where(F < 0, rl, lo[active])
            hi[active] = np.where(F > 0, rl, hi[active])
            closed = (hi[active] - lo[active] <= ROLL_RESOLUTION) & (np.abs(F) < CORNER_JUMP)
            done = (np.abs(F) < ROLL_TOLERANCE) | closed
            roll[active] = rl
            keep(res, done)
            active = active[~done]
            if active.size == 0:
                return roll, kept
    k = int(active[0])
    raise _RollNotConverged(
        f"roll iteration did not converge at y_w = {y_w[k]:.3f} mm (the least-gap point keeps "
        f"switching between contact regions; bracket {lo[k]:.3e}..{hi[k]:.3e} rad)"
    )


def _points(pair: WheelRailPair, s: _Side, res, y_w, roll, z_w, tolerance) -> ContactPoints:
    """Main and secondary contact points of one wheel, with their geometry."""
    g_main, _, g_all, y_all = res
    gap = g_all - g_main[:, None]
    # sort by gap, drop duplicates (closer than MIN_SEPARATION to a better point) and far points
    order = np.argsort(gap, axis=1)
    gap = np.take_along_axis(gap, order, axis=1)
    yk = np.take_along_axis(y_all, order, axis=1)
    keep = gap <= tolerance
    for j in range(1, yk.shape[1]):
        close = np.any((np.abs(yk[:, :j] - yk[:, j : j + 1]) < MIN_SEPARATION) & keep[:, :j], axis=1)
        keep[:, j] &= ~close
    yk = np.where(keep, yk, np.nan)
    gap = np.where(keep, gap, np.nan)
    gap[:, 0] = 0.0
    wheel = pair.wheel(s.side)
    wp = pair.wheel_placement(s.side)
    Yp, Zp = wp.to_wheelset(yk, wheel.height(yk))
    Y, Z = wheelset_to_track(Yp, Zp, y_w[:, None], roll[:, None], z_w[:, None])
    Z = Z - np.where(np.isfinite(gap), gap, 0.0)  # secondary points: the rail point below the wheel point
    y_rail, z_rail = s.rail.placement.to_rail(Y, Z)
    sgn = side_sign(s.side)
    gamma = np.arctan(wheel.slope(yk)) + sgn * roll[:, None]
    return ContactPoints(y_rail, z_rail, yk, wp.radius + wheel.height(yk), gamma, gap)


def candidate_points(table: ContactTable, tolerance: float) -> tuple[dict[Side, ContactPoints], dict[Side, np.ndarray]]:
    """Contact points of a table's wheelset positions with another gap tolerance.

    The wheelset stays where ``table`` put it (its ``y_w`` and ``roll``); every local minimum of a
    wheel's gap within ``tolerance`` [mm] of its least gap is returned (at most ``MAX_POINTS``):
    the valleys that a load may bring into contact (:mod:`rpo.contact.loaded`).

    Returns
    -------
    points : dict of side -> ContactPoints
        Column 0 is the table's main point.
    lift : dict of side -> ndarray
        Height of the wheelset centre at which that wheel touches [mm] (both equal ``table.z_w``
        for the rigid roll model).
    """
    pair = table.pair
    points, lift = {}, {}
    for sd in SIDES:
        s = _side(pair, sd)
        res = _best(s, _candidates(s, table.y_w, table.roll, tolerance), table.y_w, table.roll)
        lift[sd] = -res[0]
        points[sd] = _points(pair, s, res, table.y_w, table.roll, lift[sd], tolerance)
    return points, lift


def contact_jumps(table: ContactTable, threshold: float = 1.0) -> pd.DataFrame:
    """Contact jumps: the main rail contact point moves more than ``threshold`` [mm] between neighbouring ``y_w``.

    Returns a DataFrame with columns ``side, y_w_from, y_w_to, y_rail_from, y_rail_to, jump`` [mm].
    """
    rows = []
    for side in SIDES:
        yr = getattr(table, f"y_rail_{side}")
        d = np.diff(yr)
        for k in np.nonzero(np.abs(d) > threshold)[0]:
            rows.append((side, table.y_w[k], table.y_w[k + 1], yr[k], yr[k + 1], abs(d[k])))
    return pd.DataFrame(rows, columns=["side", "y_w_from", "y_w_to", "y_rail_from", "y_rail_to", "jump"])
