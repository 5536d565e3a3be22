"""Wheel-rail contact tables for the dynamics: the forward contact sweep at stations along the track, per patch.

At every station (a :class:`~rpo.contact.pair.WheelRailPair`: the rails' cross-section there) the rigid
contact of :func:`rpo.contact.sweep.contact_sweep` is tabulated on a uniform ``y_w`` grid.  Each wheel
has :data:`N_PATCHES` patch *slots*, and a slot is a physical contact, not a rank: ``rail_0/1`` are the
field-side and gauge-side contact bands on the running (stock) rail, ``blade_0/1`` those on the switch
blade.  Per patch: its share of the wheel's vertical load (from the undeformed gaps and Hertz
stiffnesses, :func:`rpo.stress.share_load`, at the static wheel load), the contact angle, the rolling
radius, the lateral arm from the wheelset centre, the Hertz semi-axes per N^(1/3)
(:func:`rpo.contact.hertz`), the rail contact position and Kalker's coefficients.

A contact keeps its slot along the ``y_w`` grid (continuity of its position on the wheel) and from one
station to the next (the same body, the nearest position on the wheel within :data:`_JUMP`), so that the
linear interpolation of :class:`ContactField` in ``x`` and ``y_w`` only ever blends a contact with itself.
A contact present at one grid node and absent at the neighbouring one fades out through its load share,
its geometry held at the value where it exists.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from rpo.contact.pair import WheelRailPair
from rpo.contact.sweep import contact_sweep
from rpo.dynamics.creep import kalker_coefficients
from rpo.dynamics.turnout import CN60_NO12, SwitchGeometry, blade_mask, switch_panel
from rpo.errors import SolveError
from rpo.profiles.profile import Side
from rpo.stress import contact_modulus, hertz, share_load, wheel_rail_curvatures
from rpo.track import SIDES

__all__ = [
    "COMMON_FIELDS",
    "DEFAULT_SPACING",
    "N_PATCHES",
    "PATCH_FIELDS",
    "PATCH_NAMES",
    "ContactField",
    "FieldStack",
    "SectionTable",
    "contact_field",
    "contact_fields",
    "panel_stations",
    "route_field",
    "route_fields",
    "section_table",
]

#: per-patch quantities, in the order of :attr:`SectionTable.patches` (axis 0)
PATCH_FIELDS = ("weight", "gamma", "r", "lat", "a1", "b1", "y_rail", "c11", "c22", "c23", "c33")
#: the wheelset quantities that precede the patch quantities in a field's rows (:meth:`SectionTable.common`)
COMMON_FIELDS = ("roll", "dz", "droll", "ddz", "delta_r")
#: the patch slots of a wheel: body (running/stock rail, switch blade) and band (field side, gauge side)
PATCH_NAMES = ("rail_0", "rail_1", "blade_0", "blade_1")
N_PATCHES = len(PATCH_NAMES)
#: a contact moving more than this on the wheel [mm] between grid nodes is another contact
_JUMP = 3.0
#: gap tolerance of the sweep [mm]: points within this gap share the load (about the elastic approach of a
#: 70-80 kN wheel load on a tread contact, ~0.08 mm), so that two-point contact shows as two loaded patches
GAP_TOLERANCE = 0.1
#: conformal points (lateral relative curvature B <= 0) get B = A * this, i.e. a laterally long ellipse
_CONFORMAL_B = 0.05
#: station spacing along the switch panel [mm] chosen by the convergence study (docs/dynamics.md)
DEFAULT_SPACING = 50.0
_WEIGHT = PATCH_FIELDS.index("weight")
#: Poisson's ratio of the wheel and rail steel for Kalker's coefficients [-]
_POISSON = 0.28


@dataclass(frozen=True)
class SectionTable:
    """Contact geometry of one station over a uniform ``y_w`` grid.

    Attributes
    ----------
    name : str
        Station label.
    y_w : ndarray, shape (n,)
        Wheelset lateral displacement [mm], uniform.
    roll, dz : ndarray, shape (n,)
        Wheelset roll [rad] and centre rise [mm] (rigid contact constraint).
    droll, ddz : ndarray, shape (n,)
        Their derivatives with respect to ``y_w`` [rad/mm, -].
    delta_r : ndarray, shape (n,)
        Rolling radius difference of the main points [mm].
    patches : ndarray, shape (len(PATCH_FIELDS), 2, N_PATCHES, n)
        Per quantity, side (left, right) and slot (:data:`PATCH_NAMES`): ``weight`` share of the wheel's
        vertical load [-], ``gamma`` contact angle [rad], ``r`` rolling radius [mm], ``lat`` lateral arm
        ``Y_contact - y_w`` [mm], ``a1``, ``b1`` Hertz semi-axes at 1 N [mm / N^(1/3)], ``y_rail`` rail
        contact position [mm], ``c11 .. c33`` Kalker's creep coefficients of the patch's ellipse [-].
        Where a slot has no contact its weight is 0 and its geometry is held from the nearest node of
        the grid where it has one.
    present : ndarray of bool, shape (2, N_PATCHES, n)
        Whether the slot has a contact point (loaded or within the gap tolerance).
    y_wheel : ndarray, shape (2, N_PATCHES, n)
        Wheel contact position of each slot [mm] (held like the geometry).
    level : float
        Height of the centred wheelset above the station's rails, the sweep's ``z_w - dz`` at the grid's first node
        [mm]: the rails' vertical geometry along ``x`` (a vertical track model reads it).  The sweep itself is not
        kept: a field of 286 stations would carry it to every process that integrates over it.
    """

    name: str
    y_w: np.ndarray
    roll: np.ndarray
    dz: np.ndarray
    droll: np.ndarray
    ddz: np.ndarray
    delta_r: np.ndarray
    patches: np.ndarray
    present: np.ndarray
    y_wheel: np.ndarray
    level: float

    def common(self) -> np.ndarray:
        """The wheelset quantities :data:`COMMON_FIELDS` as one array, shape (len(COMMON_FIELDS), n).

        A field's rows (:attr:`ContactField.data`, :meth:`ContactField.at`) are these, then :attr:`patches`
        flattened (quantity, side, slot): ``len(COMMON_FIELDS) + 2 N_PATCHES len(PATCH_FIELDS)`` in all."""
        return np.stack([getattr(self, f) for f in COMMON_FIELDS])


def _track_bands(yk: np.ndarray, gap: np.ndarray, centre: int) -> np.ndarray:
    """Band (0 field side / 1 gauge side) of one body's points, by continuity along the grid; -1 = unused.

    ``yk`` (n, k): wheel positions of the body's points (NaN elsewhere).  Two points: the two best loaded
    (least gap), field side first.  One point: the band whose last position (walking outward from the
    centre of the grid) is nearer.
    """
    n = yk.shape[0]
    band = np.full(yk.shape, -1, dtype=int)
    finite = np.isfinite(yk)
    count = finite.sum(axis=1)
    # rows of two or more points: the two least gaps (the first of equal ones), field side first
    rows2 = np.flatnonzero(count >= 2)
    pair = np.full((n, 2), np.nan)
    if rows2.size:
        best = np.argsort(np.where(finite, gap, np.inf)[rows2], axis=1, kind="stable")[:, :2]
        ys = yk[rows2[:, None], best]
        swap = ys[:, 1] < ys[:, 0]
        lo, hi = np.where(swap, best[:, 1], best[:, 0]), np.where(swap, best[:, 0], best[:, 1])
        band[rows2, lo], band[rows2, hi] = 0, 1
        pair[rows2] = np.stack([yk[rows2, lo], yk[rows2, hi]], axis=1)
    # rows of one point: the band nearer its last position, walking out from the centre (a Python loop over
    # Python floats: the continuity is sequential)
    first = np.argmax(finite, axis=1)
    y1 = yk[np.arange(n), first].tolist()
    counts, lows, highs = count.tolist(), pair[:, 0].tolist(), pair[:, 1].tolist()
    single: dict[int, int] = {}
    for order in (range(centre, n), range(centre, -1, -1)):
        last0 = last1 = math.nan
        for i in order:
            c = counts[i]
            if c == 0:
                continue
            if c >= 2:
                last0, last1 = lows[i], highs[i]
                continue
            y = y1[i]
            if last0 != last0 and last1 != last1:  # neither band seen yet
                k = 0
            else:
                d0 = abs(y - last0) if last0 == last0 else _JUMP
                d1 = abs(y - last1) if last1 == last1 else _JUMP
                k = 0 if d0 <= d1 else 1
            single[i] = k
            if k == 0:
                last0 = y
            else:
                last1 = y
    if single:
        rows1 = np.fromiter(single.keys(), dtype=np.intp, count=len(single))
        band[rows1, first[rows1]] = np.fromiter(single.values(), dtype=int, count=len(single))
    return band


def _match_bands(yk: np.ndarray, band: np.ndarray, prev: np.ndarray, had: np.ndarray) -> np.ndarray:
    """Re-assign one body's bands to continue the previous station's contacts (same body, nearest position).

    ``prev`` (2, n) wheel positions and ``had`` (2, n) presence of the body's bands at the previous station.
    Rows where the previous station had a contact on this body take the assignment that moves the
    contacts least on the wheel; a point farther than ``_JUMP`` from every previous contact of the body is
    a new contact and takes a band that was free there.  Other rows keep ``band`` (continuity in ``y_w``).
    A row holds at most two banded points (:func:`_track_bands`).
    """
    out = band.copy()
    used = band >= 0
    count = used.sum(axis=1)
    rows = had.any(axis=0) & (count > 0)
    # the banded points of each row in column order (a row's first two columns when it has fewer)
    first, second = np.argsort(~used, axis=1, kind="stable")[:, :2].T
    i = np.arange(band.shape[0])
    y0, y1 = yk[i, first], yk[i, second]
    p = np.where(had, prev, np.nan)
    # two points: field side first, then the pairing with the previous contacts that moves them least
    two = np.flatnonzero(rows & (count == 2))
    lo = np.where(y1[two] < y0[two], second[two], first[two])
    hi = np.where(y1[two] < y0[two], first[two], second[two])
    ylo, yhi = yk[two, lo], yk[two, hi]
    straight = np.nansum(np.abs(np.stack([ylo - p[0, two], yhi - p[1, two]])), axis=0)
    crossed = np.nansum(np.abs(np.stack([yhi - p[0, two], ylo - p[1, two]])), axis=0)
    keep = straight <= crossed
    out[two, lo] = np.where(keep, 0, 1)
    out[two, hi] = np.where(keep, 1, 0)
    # one point: the nearer previous contact, or a band free there when it is farther than _JUMP from both
    one = np.flatnonzero(rows & (count == 1))
    d = np.where(had[:, one], np.abs(y0[one] - prev[:, one]), np.inf)
    near = np.where(d[1] < d[0], 1, 0)
    new = (np.minimum(d[0], d[1]) > _JUMP) & ~had[:, one].all(axis=0)
    out[one, first[one]] = np.where(new, np.where(had[0, one], 1, 0), near)
    return out


def _hold(v: np.ndarray, have: np.ndarray, default: np.ndarray) -> np.ndarray:
    """Hold the nearest valid value along the grid (the last axis) where a slot is unused (so interpolation
    stays on it); ``default`` where it is used nowhere."""
    if not have.any():
        return default.copy()
    idx = np.arange(have.size)
    valid = idx[have]
    after = np.searchsorted(valid, idx)
    nearest = valid[np.minimum(after, valid.size - 1)]
    prev = valid[np.maximum(after - 1, 0)]
    pick = np.where(np.abs(prev - idx) < np.abs(nearest - idx), prev, nearest)
    return np.where(have, v, v[..., pick])


@dataclass(frozen=True)
class _StationPoints:
    """One station's contacts before they continue a neighbouring station's: the sweep's wheelset quantities and,
    per side and *tracked* slot (body * 2 + band by continuity along the ``y_w`` grid, :func:`_track_bands`), the
    patch quantities of the point there.  :func:`_continue` matches the slots to a previous station's, so one
    sweep serves every chain of stations it belongs to (the station spacings of a field and its convergence pair).

    ``values`` (2, N_PATCHES, len(PATCH_FIELDS), n): the point's quantities (weight: its force [N], 0 where the slot
    has no point); ``have`` (2, N_PATCHES, n): the slot has a point; ``y_wheel`` (2, N_PATCHES, n) its wheel
    position [mm]; ``fallback`` (2, len(PATCH_FIELDS), n) and ``fallback_y`` (2, n): the side's first point's, what
    a slot used nowhere on the grid holds.
    """

    name: str
    y_w: np.ndarray
    roll: np.ndarray
    dz: np.ndarray
    delta_r: np.ndarray
    level: float
    values: np.ndarray
    have: np.ndarray
    y_wheel: np.ndarray
    fallback: np.ndarray
    fallback_y: np.ndarray


def _station_points(
    pair: WheelRailPair,
    y_w: np.ndarray,
    wheel_load: float,
    name: str,
    modulus: float | None,
    poisson: float,
    blade: dict[Side, Callable[[np.ndarray], np.ndarray]] | None,
    roll_guess: np.ndarray | None,
) -> _StationPoints:
    """The contact sweep of one station and its points' patch quantities (:func:`section_table`'s parameters;
    ``roll_guess`` [rad] starts the roll iteration)."""
    y_w = np.asarray(y_w, dtype=float)
    h = np.diff(y_w)
    if y_w.size < 5 or not np.allclose(h, h[0], rtol=1e-9, atol=1e-12) or np.min(np.abs(y_w)) > 1e-9:
        raise SolveError("dynamics tables", "the y_w grid must be uniform, with at least 5 points, and contain 0")
    E = contact_modulus() if modulus is None else modulus
    table = contact_sweep(pair, y_w, gap_tolerance=GAP_TOLERANCE, roll_guess=roll_guess)
    n = y_w.size
    centre = int(np.argmin(np.abs(y_w)))
    rows = np.arange(n)
    values = np.zeros((2, N_PATCHES, len(PATCH_FIELDS), n))
    have = np.zeros((2, N_PATCHES, n), dtype=bool)
    ywheel = np.zeros((2, N_PATCHES, n))
    fallback = np.zeros((2, len(PATCH_FIELDS), n))
    fallback_y = np.zeros((2, n))
    for si, side in enumerate(SIDES):
        pts = table.points(side)
        wheel, rail = pair.wheel(side), pair.rail(side)
        valid = np.isfinite(pts.y_wheel)
        on_blade = blade[side](pts.y_rail) & valid if blade and side in blade else np.zeros_like(valid)
        slot = np.full(valid.shape, -1, dtype=int)  # tracked slot of each point: body * 2 + band
        for body, mask in enumerate((valid & ~on_blade, on_blade)):
            band = _track_bands(np.where(mask, pts.y_wheel, np.nan), pts.gap, centre)
            slot = np.where(band >= 0, 2 * body + band, slot)
        used = slot >= 0
        yw_, yr_ = np.where(used, pts.y_wheel, 0.0), np.where(used, pts.y_rail, 0.0)
        A, B = wheel_rail_curvatures(
            np.where(used, pts.r, 1.0), wheel.slope(yw_), wheel.curvature(yw_), rail.curvature(yr_)
        )
        A = np.where(used, A, 1.0)
        B = np.where(used, np.maximum(B, _CONFORMAL_B * A), 1.0)
        a1, b1, K = np.ones_like(A), np.ones_like(A), np.ones_like(A)
        hz = hertz(A[used], B[used], 1.0, E)  # only the points that exist (most rows have one of four)
        a1[used], b1[used], K[used] = hz.a, hz.b, 1.0 / hz.approach**1.5  # N = K delta^1.5
        _, forces = share_load(wheel_load, np.where(used, pts.gap, np.nan), K)
        Y, _ = pair.rail_placement(side).to_track(yr_, np.where(used, pts.z_rail, 0.0))
        c11, c22, c23, c33 = kalker_coefficients(a1, b1, poisson)
        quantities = {
            "c11": c11,
            "c22": c22,
            "c23": c23,
            "c33": c33,
            "weight": forces,
            "gamma": pts.gamma,
            "r": pts.r,
            "lat": Y - y_w[:, None],
            "a1": a1,
            "b1": b1,
            "y_rail": pts.y_rail,
        }
        stack = np.stack([np.broadcast_to(quantities[key], slot.shape) for key in PATCH_FIELDS])  # (q, n, point)
        fallback[si], fallback_y[si] = stack[:, :, 0], pts.y_wheel[:, 0]
        for k in range(N_PATCHES):
            sel = slot == k
            col = np.argmax(sel, axis=1)
            have[si, k] = sel.any(axis=1)
            ywheel[si, k] = pts.y_wheel[rows, col]
            values[si, k] = stack[:, rows, col]
            values[si, k, _WEIGHT] = np.where(have[si, k], np.nan_to_num(stack[_WEIGHT, rows, col]), 0.0)
    return _StationPoints(
        name, y_w.copy(), table.roll, table.dz, table.delta_r, float(table.z_w[0] - table.dz[0]),
        values, have, ywheel, fallback, fallback_y,
    )  # fmt: skip


def _continue(points: _StationPoints, previous: SectionTable | None) -> SectionTable:
    """The table of a station whose contacts continue those of ``previous`` (the neighbouring station of its
    chain, or none): each body's bands re-assigned to the nearest previous contact (:func:`_match_bands`), the
    geometry of a slot held where it has no contact, the weights shared out."""
    n = points.y_w.size
    rows = np.arange(n)
    out = np.zeros((len(PATCH_FIELDS), 2, N_PATCHES, n))
    present = np.zeros((2, N_PATCHES, n), dtype=bool)
    ywheel = np.zeros((2, N_PATCHES, n))
    for si in range(2):
        for body in range(2):
            sl = slice(2 * body, 2 * body + 2)
            have = points.have[si, sl].T  # (n, 2): the body's tracked bands
            band = np.where(have, np.arange(2), -1)
            if previous is not None:
                yk = np.where(have, points.y_wheel[si, sl].T, np.nan)
                band = _match_bands(yk, band, previous.y_wheel[si, sl], previous.present[si, sl])
            for j in range(2):
                k = 2 * body + j
                sel = band == j
                col = 2 * body + np.argmax(sel, axis=1)  # the tracked slot that continues as slot k
                present[si, k] = sel.any(axis=1)
                ywheel[si, k] = _hold(points.y_wheel[si, col, rows], present[si, k], points.fallback_y[si])
                out[:, si, k] = _hold(points.values[si, col, :, rows].T, present[si, k], points.fallback[si])
                out[_WEIGHT, si, k] = np.where(present[si, k], points.values[si, col, _WEIGHT, rows], 0.0)
        wsum = out[_WEIGHT, si].sum(axis=0)
        out[_WEIGHT, si] /= np.where(wsum > 0, wsum, 1.0)
    grad = lambda v: np.gradient(v, points.y_w)  # noqa: E731
    return SectionTable(
        points.name,
        points.y_w,
        points.roll,
        points.dz,
        grad(points.roll),
        grad(points.dz),
        points.delta_r,
        out,
        present,
        ywheel,
        points.level,
    )


def section_table(
    pair: WheelRailPair,
    y_w: np.ndarray,
    wheel_load: float,
    name: str = "",
    modulus: float | None = None,
    poisson: float = _POISSON,
    blade: dict[Side, Callable[[np.ndarray], np.ndarray]] | None = None,
    previous: SectionTable | None = None,
) -> SectionTable:
    """Tabulate the contact of ``pair`` for the dynamics.

    Parameters
    ----------
    pair : WheelRailPair
        Wheelset and rails at the station.
    y_w : array_like
        Uniform grid of lateral displacements [mm], containing 0.
    wheel_load : float
        Static vertical wheel load used to share the load between the patches of a wheel [N].
    name : str
        Station label (for messages).
    modulus : float, optional
        Contact modulus ``E*`` [MPa]; default steel on steel.
    poisson : float
        Poisson's ratio for Kalker's coefficients [-].
    blade : dict side -> callable, optional
        ``blade[side](y_rail) -> bool array``: which rail points lie on the switch blade (default: none).
    previous : SectionTable, optional
        The neighbouring station, whose contacts this station's continue (slot matching in ``x``); its rolls
        start the roll iteration (the same root, found in fewer iterations).

    Returns
    -------
    SectionTable
    """
    guess = previous.roll if previous is not None else None
    return _continue(_station_points(pair, y_w, wheel_load, name, modulus, poisson, blade, guess), previous)


def _interval_ends(a: SectionTable, b: SectionTable) -> list[np.ndarray]:
    """The ends of the interval between stations ``a`` and ``b``: a list of (2, nq, n) arrays.

    A slot present at one end and absent at the other gets, at the absent end, the geometry of the
    present end (weight 0 there): across the interval the contact fades through its load share, its
    geometry held, and is never blended with another contact's or an empty slot's.  A slot present at
    both ends whose contact has moved more than :data:`_JUMP` on the wheel holds two different contacts
    (the contact jumps within the interval, e.g. from the stock rail's planed face to its crown): the
    interval is then split at its middle into two halves, each slot keeping one end's geometry in its half
    (the jump a step at mid-interval, its load share continuous), so that no contact is made of two.
    Returns one array (no jump) or two (the halves ``a .. mid`` and ``mid .. b``).
    """
    n = a.y_w.size
    pa, pb = a.patches.copy(), b.patches.copy()
    only_a = a.present & ~b.present
    only_b = b.present & ~a.present
    geo = np.arange(len(PATCH_FIELDS)) != _WEIGHT
    pb[geo] = np.where(only_a, pa[geo], pb[geo])
    pa[geo] = np.where(only_b, pb[geo], pa[geo])
    ca, cb = a.common(), b.common()

    def end(common: np.ndarray, patches: np.ndarray) -> np.ndarray:
        return np.concatenate([common, patches.reshape(-1, n)])

    jump = a.present & b.present & (np.abs(a.y_wheel - b.y_wheel) > _JUMP)
    if not jump.any():
        return [np.stack([end(ca, pa), end(cb, pb)])]
    mid = 0.5 * (pa + pb)
    left, right = mid.copy(), mid.copy()  # the middle seen from a's half and from b's half
    left[geo] = np.where(jump, pa[geo], mid[geo])
    right[geo] = np.where(jump, pb[geo], mid[geo])
    cm = 0.5 * (ca + cb)
    return [np.stack([end(ca, pa), end(cm, left)]), np.stack([end(cm, right), end(cb, pb)])]


@dataclass(frozen=True)
class ContactField:
    """Contact tables of a sequence of stations along the track, interpolated in ``x`` and ``y_w``.

    Parameters
    ----------
    x : ndarray, shape (K,)
        Track positions of the stations [mm], increasing (one station: the same everywhere; before the
        first and after the last station their tables hold).
    sections : sequence of SectionTable
        Tables on one common ``y_w`` grid, their slots matched from station to station.
    """

    x: np.ndarray
    sections: tuple[SectionTable, ...]
    y0: float = field(init=False)
    step: float = field(init=False)

    def __post_init__(self) -> None:
        grid = self.sections[0].y_w
        for s in self.sections[1:]:
            if s.y_w.shape != grid.shape or not np.allclose(s.y_w, grid):
                raise SolveError("dynamics tables", "all stations must be tabulated on one y_w grid")
        if len(self.x) != len(self.sections) or np.any(np.diff(self.x) <= 0):
            raise SolveError("dynamics tables", "station positions must be increasing, one per station")
        object.__setattr__(self, "y0", float(grid[0]))
        object.__setattr__(self, "step", float(grid[1] - grid[0]))

    @cached_property
    def _intervals(self) -> tuple[np.ndarray, np.ndarray]:
        """The interval ends (intervals, y_w nodes, 2 ends, quantities) and the nodes along ``x`` [mm].

        Derived from the stations where a lookup first needs them, and not pickled (:meth:`__getstate__`):
        a field crosses between processes as its stations, a third of the bytes."""
        secs = self.sections if len(self.sections) > 1 else self.sections * 2
        xs = self.x if len(self.sections) > 1 else np.array([0.0, 1.0])
        parts, nodes = [], [float(xs[0])]
        for k, (a, b) in enumerate(zip(secs[:-1], secs[1:], strict=True)):
            ends = _interval_ends(a, b)
            parts += ends
            if len(ends) == 2:  # a contact jump: the interval's halves
                nodes.append(0.5 * float(xs[k] + xs[k + 1]))
            nodes.append(float(xs[k + 1]))
        # (intervals, y_w nodes, 2 ends, quantities): a lookup gathers both ends of a node's quantities at once
        data = np.empty((len(parts), parts[0].shape[2], 2, parts[0].shape[1]))
        for i, e in enumerate(parts):
            data[i] = e.transpose(2, 0, 1)
        return data, np.asarray(nodes)

    @property
    def data(self) -> np.ndarray:
        """Both ends of every interval's quantities, shape (intervals, y_w nodes, 2, nq) (rows as in
        :meth:`SectionTable.common`); an interval holding a contact jump is two intervals (its halves)."""
        return self._intervals[0]

    @property
    def nodes(self) -> np.ndarray:
        """The intervals' ends along ``x`` [mm]: the stations, and the middle of an interval that jumps."""
        return self._intervals[1]

    def __getstate__(self) -> dict:
        return {k: v for k, v in self.__dict__.items() if k != "_intervals"}

    @property
    def n_patches(self) -> int:
        """Patch slots per wheel (:data:`PATCH_NAMES`)."""
        return N_PATCHES

    @property
    def patch_names(self) -> tuple[str, ...]:
        """Names of the patch slots of a wheel."""
        return PATCH_NAMES

    @property
    def y_limit(self) -> tuple[float, float]:
        """Tabulated range of ``y_w`` [mm]."""
        g = self.sections[0].y_w
        return float(g[0]), float(g[-1])

    def at(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """All tabulated quantities at track positions ``x`` [mm] and displacements ``y`` [mm] (one shape).

        Returns
        -------
        ndarray, shape (nq,) + y.shape
            Rows as in :meth:`SectionTable.common`.

        Raises
        ------
        SolveError
            A wheelset outside the tabulated ``y_w`` range (flange climb or derailment).
        """
        y = np.asarray(y, dtype=float)
        if len(self.sections) == 1:
            return _bilinear(self.data, self.y0, self.step, y, 0, None)
        x = np.broadcast_to(np.asarray(x, dtype=float), y.shape)
        nodes = self.nodes
        k = np.clip(np.searchsorted(nodes, x) - 1, 0, self.data.shape[0] - 1)
        s = np.clip((x - nodes[k]) / (nodes[k + 1] - nodes[k]), 0.0, 1.0)
        return _bilinear(self.data, self.y0, self.step, y, k, s)


def _bilinear(data: np.ndarray, y0: float, step: float, y: np.ndarray, k, s) -> np.ndarray:
    """The tables ``data`` (intervals, y_w nodes, 2 ends, nq) at ``y`` [mm] in interval ``k`` at its fraction
    ``s`` (None: the first end only); shape (nq,) + y.shape.  Both ends of both ``y_w`` nodes around ``y``
    come out of one gather each."""
    u = (y - y0) / step
    n = data.shape[1]
    if np.any(u < 0.0) or np.any(u > n - 1) or not np.all(np.isfinite(u)):
        bad = float(y[~((u >= 0) & (u <= n - 1))][0])
        lo, hi = y0, y0 + step * (n - 1)
        raise SolveError(
            "dynamics",
            f"a wheelset left the contact table (y_w = {bad:.2f} mm, tabulated "
            f"{lo:g}..{hi:g} mm): flange climbing or derailment, or these rails' flange contact lies beyond the "
            "tables (raise dynamics.y_max, or y_max_blade on a diverging route)",
        )
    i = np.minimum(u.astype(np.intp), n - 2)
    t = (u - i)[..., None]
    if s is None:
        return np.moveaxis(data[k, i, 0] * (1.0 - t) + data[k, i + 1, 0] * t, -1, 0)
    both = data[k, i] * (1.0 - t[..., None]) + data[k, i + 1] * t[..., None]  # y.shape + (2 ends, nq)
    s = s[..., None]
    return np.moveaxis(both[..., 0, :] * (1.0 - s) + both[..., 1, :] * s, -1, 0)


@dataclass(frozen=True)
class FieldStack:
    """Contact fields on one ``y_w`` grid evaluated together (batched passages: rails, spacings).

    Parameters
    ----------
    fields : sequence of ContactField
        Fields tabulated on the same ``y_w`` grid; member ``j`` is looked up in ``fields[j]``.
    """

    fields: tuple[ContactField, ...]
    _c: dict = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        first = self.fields[0]
        grid = first.sections[0].y_w
        for f in self.fields[1:]:
            g = f.sections[0].y_w
            if g.shape != grid.shape or not np.allclose(g, grid):
                raise SolveError("dynamics tables", "contact fields stacked together must share one y_w grid")
        # the distinct fields (members share them: the seeds of one rails and spacing) once each, their nodes
        # on one axis, each shifted past the previous field's, so that one searchsorted finds every member's
        # interval; the fractions use the unshifted nodes
        distinct: dict[int, int] = {}
        for f in self.fields:
            distinct.setdefault(id(f), len(distinct))
        uniq = list({id(f): f for f in self.fields}.values())
        which = np.array([distinct[id(f)] for f in self.fields])
        span = 1.0 + max(float(f.nodes[-1] - f.nodes[0]) for f in uniq)
        origin = np.array([u * span - f.nodes[0] for u, f in enumerate(uniq)])
        first = np.cumsum([0] + [f.nodes.size for f in uniq[:-1]])
        count = np.array([f.data.shape[0] for f in uniq])
        nodes = np.concatenate([f.nodes for f in uniq])
        object.__setattr__(
            self,
            "_c",
            {
                "data": np.concatenate([f.data for f in uniq]) if len(uniq) > 1 else uniq[0].data,
                "nodes": nodes,
                "shifted": nodes + np.repeat(origin, [f.nodes.size for f in uniq]),
                "origin": origin[which],
                "first": first[which],
                "last": (first + count - 1)[which],
                # a field's intervals are its nodes but one: field u's data start u rows before its nodes do
                "rows": which,
            },
        )

    @property
    def y_limit(self) -> tuple[float, float]:
        """Tabulated range of ``y_w`` [mm]."""
        return self.fields[0].y_limit

    def at(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """All tabulated quantities at ``x``, ``y`` [mm] of shape (..., members); shape (nq,) + y.shape."""
        c = self._c
        y = np.asarray(y, dtype=float)
        x = np.broadcast_to(np.asarray(x, dtype=float), y.shape)
        k = np.clip(np.searchsorted(c["shifted"], x + c["origin"]) - 1, c["first"], c["last"])
        nodes = c["nodes"]
        s = np.clip((x - nodes[k]) / (nodes[k + 1] - nodes[k]), 0.0, 1.0)
        f0 = self.fields[0]
        return _bilinear(c["data"], f0.y0, f0.step, y, k - c["rows"], s)


def contact_field(
    pairs: Sequence[WheelRailPair],
    x: Sequence[float],
    y_w: np.ndarray,
    wheel_load: float,
    names: Sequence[str] | None = None,
    blades: Sequence[dict | None] | None = None,
) -> ContactField:
    """Tabulate the stations ``pairs`` at ``x`` [mm] (see :func:`section_table`) into a :class:`ContactField`.

    ``blades`` (one per station, optional): the blade classifier of each station's rails.
    """
    return contact_fields(pairs, x, y_w, wheel_load, names, blades)[0]


def contact_fields(
    pairs: Sequence[WheelRailPair],
    x: Sequence[float],
    y_w: np.ndarray,
    wheel_load: float,
    names: Sequence[str] | None = None,
    blades: Sequence[dict | None] | None = None,
    chains: Sequence[Sequence[int]] | None = None,
) -> list[ContactField]:
    """Several fields over subsets of one set of stations, each station swept once.

    ``chains``: per field the indices of its stations into ``pairs`` (increasing; default one field of all).
    Each field's contacts continue from station to station along its own chain.  The stations are swept chain
    by chain, each new one's roll iteration started from its previous station in that chain: the first chain's
    field is exactly :func:`contact_field` of its stations alone; a later chain's stations that an earlier
    chain swept started from another guess, so its field equals its own alone to the roll iteration's tolerance
    (on the worn CN60 switch at 0.025 m: rolls within 3e-7 rad, and at 2 of 183 000 nodes the other root of a
    near-degenerate contact).
    """
    n = len(pairs)
    names = list(names) if names is not None else [f"station {i}" for i in range(n)]
    blades = list(blades) if blades is not None else [None] * n
    chains = [list(c) for c in chains] if chains is not None else [list(range(n))]
    x = np.asarray(x, dtype=float)
    if x.shape != (n,) or len(names) != n or len(blades) != n:
        raise SolveError(
            "dynamics tables",
            f"{n} stations need {n} positions, names and blades (got {x.size}, {len(names)}, {len(blades)})",
        )
    for c in chains:
        if not c or np.any(np.diff(c) <= 0) or c[0] < 0 or c[-1] >= n:
            raise SolveError("dynamics tables", f"a chain of stations must be increasing indices below {n}: {c}")
    uses = Counter(i for chain in chains for i in chain)
    points: dict[int, _StationPoints] = {}  # the swept stations a later chain still needs
    fields = []
    for chain in chains:
        tables: list[SectionTable] = []
        for i in chain:
            previous = tables[-1] if tables else None
            if i not in points:
                guess = previous.roll if previous is not None else None
                points[i] = _station_points(pairs[i], y_w, wheel_load, names[i], None, _POISSON, blades[i], guess)
            tables.append(_continue(points[i], previous))
            uses[i] -= 1
            if not uses[i]:
                del points[i]
        fields.append(ContactField(x[chain], tuple(tables)))
    return fields


def panel_stations(spacing: float, geometry: SwitchGeometry = CN60_NO12) -> np.ndarray:
    """Stations of the switch panel [mm from the toe]: the plain rail 1 mm before the toe, then every
    ``spacing`` [mm] from the toe, and the end of the panel."""
    if not spacing > 0:
        raise SolveError("dynamics tables", f"station spacing must be > 0 mm, got {spacing!r}")
    L = geometry.length
    return np.unique(np.concatenate([[-1.0], np.arange(0.0, L, spacing), [L]]))


def route_field(
    pair: WheelRailPair,
    side: Side,
    toe: float,
    y_w: np.ndarray,
    wheel_load: float,
    spacing: float = DEFAULT_SPACING,
    geometry: SwitchGeometry = CN60_NO12,
) -> ContactField:
    """The contact field of a switch panel with its blade on ``side``, toe at track position ``toe`` [mm].

    Either route: on the through route of a right-hand turnout the blade is the right rail, on its
    diverging route the left rail (the curved blade against the straight stock rail); the stock rail
    leaves the route's gauge line by ``x^2 / 2R`` in both views.  Stations every ``spacing`` [mm].
    """
    return route_fields(pair, side, toe, y_w, wheel_load, (spacing,), geometry)[0]


def route_fields(
    pair: WheelRailPair,
    side: Side,
    toe: float,
    y_w: np.ndarray,
    wheel_load: float,
    spacings: Sequence[float],
    geometry: SwitchGeometry = CN60_NO12,
) -> list[ContactField]:
    """:func:`route_field` at each of ``spacings`` [mm], every station swept once (:func:`contact_fields`): the
    coarsest spacing's stations are swept first, so its field is exactly :func:`route_field` at that spacing
    alone (a run's own spacing, its convergence pair the finer), the finer ones to the roll iteration's
    tolerance."""
    if not spacings:
        raise SolveError("dynamics tables", "route_fields needs at least one station spacing")
    order = sorted(range(len(spacings)), key=lambda i: -spacings[i])
    at = [panel_stations(spacings[i], geometry) for i in order]
    xs = at[0]
    for s in at[1:]:  # a station within 1e-6 mm of a coarser spacing's is that station
        xs = np.sort(np.concatenate([xs, s[np.abs(s[:, None] - xs[None, :]).min(axis=1) > 1e-6]]))
    chains = [np.argmin(np.abs(s[:, None] - xs[None, :]), axis=1).tolist() for s in at]
    pairs = switch_panel(pair, side, xs, geometry)
    running, cant, depth = pair.rail(side), pair.track.cant, pair.track.gauge_depth
    blades = [{side: (lambda yr, xi=float(xi): blade_mask(running, geometry, xi, cant, depth, yr))} for xi in xs]
    names = [f"switch x={xi / 1e3:.3f} m" for xi in xs]
    fields = contact_fields(pairs, toe + xs, y_w, wheel_load, names, blades, chains)
    return [fields[order.index(i)] for i in range(len(spacings))]
