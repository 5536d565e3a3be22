"""Load sharing between the contacts of a wheel, and the stress sweep over a contact table.

For each wheelset position of a :class:`~rpo.contact.sweep.ContactTable` and
each wheel, the wheel load ``Q`` is split between the wheel's contact points
from their undeformed gaps and Hertz stiffnesses, and each contact is solved
with the requested models: Hertz, Kik-Piotrowski (``"kp"``) and the exact
half-space BEM (``"bem"``), all fed by the real undeformed gap between the two
profiles around the contact point (:mod:`rpo.contact.local_gap`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import pandas as pd

from rpo.contact.halfspace import HalfSpaceContact, solve_normal
from rpo.contact.hertz import hertz, hertz_compliance, hertz_validity, wheel_rail_curvatures
from rpo.contact.kik_piotrowski import KPContact, kik_piotrowski
from rpo.contact.loaded import KP_STEP, group_regions, patch_groups
from rpo.contact.local_gap import WINDOW, LocalGap, local_gaps
from rpo.contact.materials import DEFAULT_WHEEL_LOAD, STEEL, Material, contact_modulus
from rpo.contact.sweep import ContactTable
from rpo.errors import StressError
from rpo.profiles.profile import Side
from rpo.track import SIDES

__all__ = ["Model", "MODELS", "PressureMap", "StressTable", "share_load", "stress_sweep", "pressure_maps"]

Model = Literal["hertz", "kp", "bem"]
#: all stress models, in order of cost
MODELS: tuple[Model, ...] = ("hertz", "kp", "bem")
#: Hertz is refused when the lateral relative curvature varies by more than this fraction over the patch
CURVATURE_TOLERANCE = 0.25
#: the BEM domain is the region where the gap is below this factor times the estimated approach
_DOMAIN_FACTOR = 1.15
#: how many times the BEM cell size is halved at a contact whose patch spans too few cells
BEM_REFINEMENTS = 3
#: gap given to grid cells that belong to another contact point of the same wheel [mm]
_OTHER = 1.0e3


def share_load(
    load: float | np.ndarray,
    gap: np.ndarray,
    stiffness: np.ndarray,
    rtol: float = 1.0e-12,
    cos_gamma: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Split a vertical wheel load between contact points with a common vertical approach.

    Parameters
    ----------
    load : float or ndarray, shape (n,)
        Vertical wheel load ``Q`` > 0 [N].
    gap : ndarray, shape (n, k)
        Undeformed vertical gap ``g_i >= 0`` of each contact point of the wheel [mm];
        NaN for no point.  At least one point per row must have a finite gap.
    stiffness : ndarray, shape (n, k)
        Hertz coefficient ``K_i`` of ``N_i = K_i delta_i^(3/2)`` (``delta_i`` the normal approach)
        [N/mm^1.5].
    rtol : float
        Relative tolerance of the Newton iteration on the approach.
    cos_gamma : ndarray, shape (n, k), optional
        Cosine of each point's contact angle; default 1 (all normals vertical).

    Returns
    -------
    approach : ndarray, shape (n,)
        Common vertical approach ``delta`` [mm] measured from first touch of the point of least gap.
    forces : ndarray, shape (n, k)
        Normal forces ``N_i = K_i (max(delta - g_i, 0) cos(gamma_i))^(3/2)`` [N] (NaN where there is no point).

    Raises
    ------
    StressError
        A non-positive load, a negative gap or stiffness, a cosine outside (0, 1], or a row with no point.

    Notes
    -----
    Frictionless contact: the forces are normal to the surfaces, so the vertical balance of the wheel
    is ``sum_i N_i cos(gamma_i) = Q``; a vertical approach ``delta - g_i`` of the wheel is an approach
    ``(delta - g_i) cos(gamma_i)`` along the contact normal.  A single contact thus carries
    ``N = Q / cos(gamma)``: 2.8 Q on a flange at 70 degrees.  The left side of
    ``sum_i K_i cos(gamma_i)^(5/2) max(delta - g_i, 0)^(3/2) = Q`` is convex and increasing in
    ``delta``, so Newton's method started from the right (the approach the least-gap point alone would
    need) converges monotonically.
    """
    g = np.atleast_2d(np.asarray(gap, dtype=float))
    K = np.atleast_2d(np.asarray(stiffness, dtype=float))
    Q = np.broadcast_to(np.asarray(load, dtype=float), (g.shape[0],))
    if not np.all(np.isfinite(Q) & (Q > 0.0)):
        bad = Q[~(np.isfinite(Q) & (Q > 0.0))][0]
        raise StressError(f"wheel load must be a finite force > 0 N, got {bad} N")
    have = np.isfinite(g)
    if not np.all(have.any(axis=1)):
        raise StressError("load sharing: a wheel has no contact point")
    if np.any(g[have] < 0.0) or np.any(~(K[have] > 0.0)):
        raise StressError("load sharing: gaps must be >= 0 mm and stiffnesses > 0")
    c = np.ones_like(g) if cos_gamma is None else np.atleast_2d(np.asarray(cos_gamma, dtype=float))
    if not np.all((c[have] > 0.0) & (c[have] <= 1.0)):
        raise StressError("load sharing: the contact angles' cosines must lie in (0, 1]")
    gg = np.where(have, g, np.inf)
    # vertical force of point i: K_i cos^(5/2) (delta - g_i)^(3/2)
    KK = np.where(have, K * c**2.5, 0.0)
    g0 = gg.min(axis=1)
    k0 = KK[np.arange(g.shape[0]), gg.argmin(axis=1)]
    delta = g0 + (Q / k0) ** (2.0 / 3.0)
    for _ in range(100):
        d = np.maximum(delta[:, None] - gg, 0.0)
        F = np.sum(KK * d**1.5, axis=1) - Q
        dF = np.sum(1.5 * KK * np.sqrt(d), axis=1)
        step = F / dF
        delta = delta - step
        if np.all(np.abs(step) <= rtol * delta):
            break
    forces = np.where(have, KK * np.maximum(delta[:, None] - gg, 0.0) ** 1.5 / np.where(have, c, 1.0), np.nan)
    return delta, forces


@dataclass(frozen=True)
class PressureMap:
    """Pressure field of one contact, in its contact frame, for plotting.

    Attributes
    ----------
    model : {"kp", "bem"}
    y_w : float
        Wheelset lateral displacement [mm].
    side : {"left", "right"}
    contact : int
        Contact point index (0 = main point).
    x, eta : ndarray
        Rolling and lateral (along the common tangent, toward the gauge side)
        coordinates of the grid, from the contact point [mm].
    pressure : ndarray, shape (x.size, eta.size)
        Pressure [MPa].
    normal_force : float
        Force carried [N].
    Y, Z : ndarray, shape (eta.size,)
        Track-frame position of the lateral grid on the tangent line [mm],
        to draw the patch on the profiles.
    """

    model: str
    y_w: float
    side: str
    contact: int
    x: np.ndarray
    eta: np.ndarray
    pressure: np.ndarray
    normal_force: float
    Y: np.ndarray
    Z: np.ndarray

    @property
    def p_max(self) -> float:
        """Peak pressure [MPa]."""
        return float(self.pressure.max())


@dataclass(frozen=True)
class StressTable:
    """Normal-contact results of a sweep: one entry per ``y_w``, side and contact point.

    Array attributes (all of length ``n_rows``): ``y_w`` [mm], ``side``,
    ``contact`` (0 = main point), ``patch`` (the contact whose patch this
    point belongs to: itself, or the main point when their interpenetration
    regions connect; a merged point carries no force of its own and has NaN
    stresses), ``gap`` (undeformed gap [mm]), ``y_rail``,
    ``y_wheel`` [mm], ``gamma`` [rad], ``normal_force`` [N], ``A``, ``B``
    [1/mm], Hertz ``a`` (rolling), ``b`` (lateral) [mm], ``p_max_hertz``
    [MPa], ``area_hertz`` [mm^2], ``hertz_status`` (``""`` where Hertz's
    assumptions hold, else why they do not: its values are then kept as a
    reference where the contact is elliptic (A, B > 0) and NaN where it is
    not), Kik-Piotrowski ``p_max_kp`` [MPa], ``area_kp``
    [mm^2], ``width_kp`` [mm], ``kp_status``, BEM ``p_max_bem`` [MPa], ``area_bem``
    [mm^2], ``width_bem``, ``length_bem`` [mm], ``force_bem`` (the force
    balance of the solution [N]) and ``bem_status``.  Values of models not
    run are NaN.
    """

    y_w: np.ndarray
    side: np.ndarray
    contact: np.ndarray
    patch: np.ndarray
    gap: np.ndarray
    y_rail: np.ndarray
    y_wheel: np.ndarray
    gamma: np.ndarray
    normal_force: np.ndarray
    A: np.ndarray
    B: np.ndarray
    a: np.ndarray
    b: np.ndarray
    p_max_hertz: np.ndarray
    area_hertz: np.ndarray
    hertz_status: np.ndarray
    p_max_kp: np.ndarray
    area_kp: np.ndarray
    width_kp: np.ndarray
    kp_status: np.ndarray
    p_max_bem: np.ndarray
    area_bem: np.ndarray
    width_bem: np.ndarray
    length_bem: np.ndarray
    force_bem: np.ndarray
    bem_status: np.ndarray
    load: float = field(default=DEFAULT_WHEEL_LOAD)
    grid: float = field(default=0.2)
    models: tuple[str, ...] = field(default=MODELS)

    #: the DataFrame columns, in order
    COLUMNS = (
        "y_w",
        "side",
        "contact",
        "patch",
        "gap",
        "y_rail",
        "y_wheel",
        "gamma",
        "normal_force",
        "A",
        "B",
        "a",
        "b",
        "p_max_hertz",
        "area_hertz",
        "hertz_status",
        "p_max_kp",
        "area_kp",
        "width_kp",
        "kp_status",
        "p_max_bem",
        "area_bem",
        "width_bem",
        "length_bem",
        "force_bem",
        "bem_status",
    )

    def to_dataframe(self) -> pd.DataFrame:
        """One row per ``y_w``, side and contact (mm, rad, N, MPa, mm^2)."""
        return pd.DataFrame({name: getattr(self, name) for name in self.COLUMNS})


def main_contacts(frame: pd.DataFrame, y_end: float) -> pd.DataFrame:
    """The rows of a :meth:`StressTable.to_dataframe` frame that hold each rail's main contact
    (``contact == 0``) within the design range ``|y_w| <= y_end`` [mm] (the nodes at ``±y_end`` included)."""
    return frame[(frame.contact == 0) & (frame.y_w.abs() <= y_end + 1e-9)]


# -- the per-side pipeline ------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Contacts:
    """All contacts of one side at the selected positions (flattened), with their results."""

    side: Side
    pos: np.ndarray
    j: np.ndarray
    gaps: list[LocalGap]
    eta: np.ndarray
    row: dict
    kp: KPContact | None
    bem: list[HalfSpaceContact | None]


def _check_inputs(load: float, models: tuple[str, ...], grid: float) -> None:
    if not (np.isfinite(load) and load > 0.0):
        raise StressError(f"wheel load must be a finite force > 0 N, got {load} N")
    unknown = [m for m in models if m not in MODELS]
    if unknown or not models:
        raise StressError(f"stress models must be a non-empty subset of {MODELS}, got {tuple(models)}")
    if not (np.isfinite(grid) and 0.0 < grid <= 2.0):
        raise StressError(f"BEM grid = {grid} mm; expected a cell size in (0, 2] mm (default 0.2)")


def _bem_one(
    lg: LocalGap, N: float, kp: KPContact, q: int, grid: float, modulus: float
) -> tuple[HalfSpaceContact, str]:
    """BEM solution of one contact, its domain sized from (and started at) its Kik-Piotrowski solution."""
    delta_est = float(kp.approach[q])
    eta_f = KP_STEP * np.arange(-int(WINDOW / KP_STEP) + 1, int(WINDOW / KP_STEP))
    f = lg.lateral(eta_f)
    kx = lg.curvature_x(eta_f)
    level = _DOMAIN_FACTOR * delta_est
    for _attempt in range(4):
        j0 = int(np.nanargmin(f))
        below = np.nan_to_num(f, nan=np.inf) <= f[j0] + level
        lo = j0
        while lo > 0 and below[lo - 1]:
            lo -= 1
        hi = j0
        while hi < f.size - 1 and below[hi + 1]:
            hi += 1
        if lo == 0 or hi == f.size - 1:
            raise StressError(f"BEM: the contact region is wider than the {2 * WINDOW:g} mm sampled window")
        room = np.maximum(f[j0] + level - f[lo : hi + 1], 0.0)
        x_half = float(np.nanmax(np.sqrt(2.0 * room / kx[lo : hi + 1])))
        e0 = grid * np.floor(eta_f[lo] / grid) - grid
        e1 = grid * np.ceil(eta_f[hi] / grid) + grid
        eta = np.arange(round(e0 / grid), round(e1 / grid) + 1) * grid
        nxh = int(np.ceil(x_half / grid)) + 1
        x = grid * np.arange(-nxh, nxh + 1)
        g = lg.surface(x, eta)
        cut = ~np.isfinite(g)
        g = np.where(cut, _OTHER, g)
        xl = np.interp(eta, kp.y, kp.half_length[q])
        start = np.sqrt(np.maximum(xl[None, :] ** 2 - x[:, None] ** 2, 0.0))
        res = solve_normal(g, grid, grid, N, modulus, x=x, y=eta, initial=start)
        if res.approach <= level * (1.0 + 1e-9):
            status = ""
            if cut.any():
                near = np.zeros_like(cut)
                near[1:, :] |= cut[:-1, :]
                near[:-1, :] |= cut[1:, :]
                near[:, 1:] |= cut[:, :-1]
                near[:, :-1] |= cut[:, 1:]
                if (near & res.contact).any():
                    status = "patch cut at the boundary with another contact point of the wheel"
            return res, status
        level = 1.3 * res.approach
    raise StressError("BEM: the estimated contact domain did not contain the patch after 4 enlargements")


def _bem_refined(
    lg: LocalGap, N: float, kp: KPContact, q: int, grid: float, modulus: float
) -> tuple[HalfSpaceContact, str]:
    """:func:`_bem_one`, with the cell size halved (up to :data:`BEM_REFINEMENTS` times) where the patch spans
    too few cells; the status then says so.  Raises StressError (with the finest cell tried) if that fails."""
    h = grid
    for k in range(BEM_REFINEMENTS + 1):
        try:
            res, st = _bem_one(lg, N, kp, q, h, modulus)
        except StressError as err:
            if "too coarse" not in str(err) or k == BEM_REFINEMENTS:
                raise
            h *= 0.5
            continue
        if k:
            note = f"grid refined to {h:g} mm here (the patch spans too few {grid:g} mm cells)"
            st = f"{note}; {st}" if st else note
        return res, st
    raise AssertionError("unreachable")


def _side_contacts(
    table: ContactTable,
    side: Side,
    sel: np.ndarray,
    load: float,
    models: tuple[str, ...],
    grid: float,
    wheel: Material,
    rail: Material,
    keep_fields: bool,
    progress: Callable[[int], None] | None = None,
) -> _Contacts:
    pair = table.pair
    P = table.points(side)
    Y = P.y_wheel[sel]
    missing = ~np.isfinite(Y[:, 0])
    if missing.any():
        k = int(sel[np.flatnonzero(missing)[0]])
        raise StressError(f"no {side} wheel contact at y_w = {table.y_w[k]:.3f} mm; cannot compute stresses there")
    modulus = contact_modulus(wheel, rail)
    eta = KP_STEP * np.arange(-int(WINDOW / KP_STEP) + 1, int(WINDOW / KP_STEP))
    m = sel.size
    free = np.full(m, np.inf)
    lgs_main = local_gaps(
        pair,
        side,
        table.y_w[sel],
        table.roll[sel],
        table.z_w[sel],
        Y[:, 0],
        P.y_rail[sel, 0],
        P.gap[sel, 0],
        -free,
        free,
    )
    group = patch_groups(lgs_main, Y, eta, load, modulus)
    lo, hi = group_regions(Y, group)
    # representatives of the patches: their own column
    rep = group == np.arange(Y.shape[1])[None, :]
    ii, jj = np.nonzero(rep)
    pos = sel[ii]
    bounded = np.isfinite(lo[ii, jj]) | np.isfinite(hi[ii, jj])
    lgs = [lgs_main[i] if (j == 0 and not b) else None for i, j, b in zip(ii, jj, bounded, strict=True)]
    redo = np.flatnonzero([g is None for g in lgs])
    if redo.size:
        more = local_gaps(
            pair,
            side,
            table.y_w[pos[redo]],
            table.roll[pos[redo]],
            table.z_w[pos[redo]],
            P.y_wheel[pos[redo], jj[redo]],
            P.y_rail[pos[redo], jj[redo]],
            P.gap[pos[redo], jj[redo]],
            lo[ii[redo], jj[redo]],
            hi[ii[redo], jj[redo]],
        )
        for q, i in enumerate(redo):
            lgs[i] = more[q]
    w_prof, r_prof = pair.wheel(side), pair.rail(side)
    y_wh, y_rl = P.y_wheel[pos, jj], P.y_rail[pos, jj]
    A, B = wheel_rail_curvatures(P.r[pos, jj], w_prof.slope(y_wh), w_prof.curvature(y_wh), r_prof.curvature(y_rl))
    why = hertz_validity(A, B)
    merged_main = (group[ii] == 0).sum(axis=1) > 1
    why = np.where(
        (why == "") & merged_main & (jj == 0), "patch merged with a secondary contact point (non-elliptic)", why
    )
    ok = hertz_validity(A, B) == ""
    F = np.array([g.lateral(eta) for g in lgs])
    KX = np.array([g.curvature_x(eta) for g in lgs])
    # stiffness for the load split: Hertz where it applies, else the secant of Kik-Piotrowski at N = Q / cos(gamma)
    cos_g = np.cos(P.gamma[pos, jj])
    stiff = np.full(A.shape, np.nan)
    if ok.any():
        stiff[ok] = hertz_compliance(A[ok], B[ok], modulus) ** -1.5
    if (~ok).any():
        n_alone = load / cos_g[~ok]
        kq = kik_piotrowski(eta, F[~ok], KX[~ok], n_alone, modulus, on_truncation="flag")
        stiff[~ok] = n_alone / kq.approach**1.5
    gap_mat = np.full(rep.shape, np.nan)
    gap_mat[ii, jj] = P.gap[pos, jj]
    k_mat = np.full(rep.shape, np.nan)
    k_mat[ii, jj] = stiff
    c_mat = np.full(rep.shape, np.nan)
    c_mat[ii, jj] = cos_g
    # frictionless vertical balance of the wheel: sum N_i cos(gamma_i) = Q (docs/stress.md)
    _, forces = share_load(load, gap_mat, k_mat, cos_gamma=c_mat)
    N = forces[ii, jj]
    loaded = N > 0.0
    n = N.size
    nan = np.full(n, np.nan)
    row = {
        "y_w": table.y_w[pos],
        "side": np.full(n, side, dtype=object),
        "contact": jj,
        "patch": jj.copy(),
        "gap": P.gap[pos, jj],
        "y_rail": y_rl,
        "y_wheel": y_wh,
        "gamma": P.gamma[pos, jj],
        "normal_force": N,
        "A": A,
        "B": B,
    }
    # Hertz, with the check that the lateral curvature is constant over the patch
    a, b, p_h, area_h = nan.copy(), nan.copy(), nan.copy(), nan.copy()
    status = why.astype(object)
    hz = ok & loaded  # every elliptic contact gets Hertz values; ``status`` says where they are not valid
    if "hertz" in models and hz.any():
        h = hertz(A[hz], B[hz], N[hz], modulus)
        a[hz], b[hz], p_h[hz], area_h[hz] = h.a, h.b, h.p_max, h.area
        for q, i in enumerate(np.flatnonzero(hz)):
            inside = np.abs(eta) <= h.b[q]
            curv = 0.5 * lgs[i].curvature_y(eta[inside])
            var = float(np.max(np.abs(curv - B[i])) / B[i])
            # outside its assumptions the Hertz values are kept (a reference the other models are compared
            # with) and the status says why they do not describe this contact
            if status[i]:
                continue
            if h.b[q] >= eta[-1] or not np.all(np.isfinite(curv)):
                status[i] = (
                    f"the Hertz patch (b = {h.b[q]:.3g} mm) is wider than the profiles around the "
                    "contact: curvature not constant over the patch"
                )
            elif var > CURVATURE_TOLERANCE:
                status[i] = (
                    f"lateral relative curvature varies by {100 * var:.0f} % over the Hertz patch "
                    f"(> {100 * CURVATURE_TOLERANCE:.0f} %): curvature not constant over the patch"
                )
    if "hertz" not in models:
        status[:] = "not run"
    row.update(a=a, b=b, p_max_hertz=p_h, area_hertz=area_h, hertz_status=status)
    # Kik-Piotrowski (also sizes the BEM domain)
    kp = None
    p_kp, area_kp, width_kp = nan.copy(), nan.copy(), nan.copy()
    kstat = np.full(n, "" if "kp" in models else "not run", dtype=object)
    if loaded.any() and ("kp" in models or "bem" in models):
        kp = kik_piotrowski(eta, F[loaded], KX[loaded], N[loaded], modulus, on_truncation="flag")
        if "kp" in models:
            p_kp[loaded], area_kp[loaded], width_kp[loaded] = kp.p_max, kp.area, kp.width
            rows = np.flatnonzero(loaded)
            kstat[rows[kp.jump]] = (
                "the force falls in a jump of N(delta) (a second valley joins): larger patch, pressure scaled"
            )
            kstat[rows[kp.truncated]] = "patch cut at the edge of its region"
    if "kp" in models:
        for arr in (p_kp, area_kp, width_kp):
            arr[~loaded] = 0.0
    row.update(p_max_kp=p_kp, area_kp=area_kp, width_kp=width_kp, kp_status=kstat)
    # BEM
    p_b, area_b, width_b, length_b, force_b = (nan.copy() for _ in range(5))
    bstat = np.full(n, "" if "bem" in models else "not run", dtype=object)
    bems: list[HalfSpaceContact | None] = [None] * n
    if "bem" in models and kp is not None:
        for q, i in enumerate(np.flatnonzero(loaded)):
            try:
                res, st = _bem_refined(lgs[i], float(N[i]), kp, q, grid, modulus)
            except StressError as err:
                bstat[i] = str(err)
                continue
            finally:
                if progress is not None:
                    progress(1)
            x0, x1, e0, e1 = res.extent
            p_b[i], area_b[i], force_b[i] = res.p_max, res.area, res.force
            width_b[i], length_b[i] = e1 - e0, x1 - x0
            bstat[i] = st
            if keep_fields:
                bems[i] = res
    if "bem" in models:
        for arr in (p_b, area_b, width_b, length_b, force_b):
            arr[~loaded] = 0.0
    row.update(
        p_max_bem=p_b, area_bem=area_b, width_bem=width_b, length_bem=length_b, force_bem=force_b, bem_status=bstat
    )
    # points merged into another point's patch: a row each, carrying nothing of their own
    mi, mj = np.nonzero((group >= 0) & ~rep)
    if mi.size:
        extra = {key: np.full(mi.size, np.nan) for key in row}
        extra.update(
            y_w=table.y_w[sel[mi]],
            side=np.full(mi.size, side, dtype=object),
            contact=mj,
            patch=group[mi, mj],
            gap=P.gap[sel[mi], mj],
            y_rail=P.y_rail[sel[mi], mj],
            y_wheel=P.y_wheel[sel[mi], mj],
            gamma=P.gamma[sel[mi], mj],
            normal_force=np.zeros(mi.size),
        )
        text = np.array([f"merged into the patch of contact {g}" for g in group[mi, mj]], dtype=object)
        extra.update(hertz_status=text, kp_status=text.copy(), bem_status=text.copy())
        row = {key: np.concatenate([row[key], extra[key]]) for key in row}
    return _Contacts(side, pos, jj, lgs, eta, row, kp if keep_fields else None, bems)


def stress_sweep(
    table: ContactTable,
    load: float = DEFAULT_WHEEL_LOAD,
    models: tuple[str, ...] = MODELS,
    grid: float = 0.2,
    wheel: Material = STEEL,
    rail: Material = STEEL,
    progress: Callable[[int], None] | None = None,
) -> StressTable:
    """Normal contact stresses over a contact sweep.

    Parameters
    ----------
    table : ContactTable
        Result of :func:`rpo.contact.sweep.contact_sweep` (its ``pair`` supplies the profiles).
    load : float
        Wheel load ``Q`` per wheel [N]; default :data:`~rpo.contact.materials.DEFAULT_WHEEL_LOAD`
        (half a 17 t axle load, 83.4 kN).
    models : tuple of {"hertz", "kp", "bem"}
        Models to run.  The load split between the contact points of a wheel
        always uses Hertz stiffnesses (Kik-Piotrowski's where Hertz does not apply).
    grid : float
        BEM cell size [mm]; default 0.2.
    wheel, rail : Material
        Elastic constants; default steel (E = 210 000 MPa, nu = 0.28).
    progress : callable, optional
        Called with 1 after each BEM contact solved (for a progress bar; the number of contacts is
        :attr:`rpo.stress.cost.BemEstimate.contacts`).

    Returns
    -------
    StressTable
        One entry per ``y_w``, side and contact point.

    Raises
    ------
    StressError
        A non-positive load, unknown models, an implausible grid or a position
        without contact.  A contact outside Hertz's validity is not an error:
        ``hertz_status`` says why.  Where a BEM patch spans too few cells the
        grid is refined there (``bem_status`` says so); any BEM failure at one
        contact is recorded in ``bem_status`` and the sweep goes on.
    """
    models = tuple(models)
    _check_inputs(load, models, grid)
    sel = np.arange(table.y_w.size)
    parts = [
        _side_contacts(table, side, sel, load, models, grid, wheel, rail, keep_fields=False, progress=progress).row
        for side in SIDES
    ]
    cols = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    side_key = np.array([0 if s == "left" else 1 for s in cols["side"]])
    order = np.lexsort((cols["contact"], side_key, cols["y_w"]))
    cols = {k: v[order] for k, v in cols.items()}
    return StressTable(**cols, load=float(load), grid=float(grid), models=models)


def pressure_maps(
    table: ContactTable,
    y_w: float,
    side: Side,
    load: float = DEFAULT_WHEEL_LOAD,
    model: Literal["kp", "bem"] = "bem",
    grid: float = 0.2,
    wheel: Material = STEEL,
    rail: Material = STEEL,
) -> tuple[PressureMap, ...]:
    """Pressure fields of the contacts of one wheel at one position, for plotting.

    Parameters
    ----------
    table : ContactTable
        Contact sweep.
    y_w : float
        Lateral displacement [mm]; the nearest tabulated position is used
        (it must be within 1e-6 mm).
    side : {"left", "right"}
        The wheel.
    load : float
        Wheel load [N].
    model : {"kp", "bem"}
        Kik-Piotrowski field (semi-ellipses on the KP strips, sampled on the
        BEM-sized ``grid`` along ``x``) or the BEM solution.
    grid : float
        Cell size [mm].
    wheel, rail : Material
        Elastic constants.

    Returns
    -------
    tuple of PressureMap
        One per loaded contact point (main point first).

    Raises
    ------
    StressError
        ``y_w`` not in the table, a bad side or model, or any error of :func:`stress_sweep`.
    """
    if side not in SIDES:
        raise StressError(f"side must be 'left' or 'right', got {side!r}")
    if model not in ("kp", "bem"):
        raise StressError(f"pressure maps exist for the 'kp' and 'bem' models, not {model!r}")
    _check_inputs(load, (model,), grid)
    k = int(np.argmin(np.abs(table.y_w - y_w)))
    if abs(table.y_w[k] - y_w) > 1e-6:
        raise StressError(f"y_w = {y_w} mm is not a position of the contact table (nearest {table.y_w[k]} mm)")
    res = _side_contacts(table, side, np.array([k]), load, (model,), grid, wheel, rail, keep_fields=True)
    N = res.row["normal_force"]
    out = []
    q = 0
    for i, lg in enumerate(res.gaps):
        if not N[i] > 0.0:
            continue
        if model == "bem":
            field_ = res.bem[i]
            if field_ is None:
                raise StressError(
                    f"BEM failed for the {side} wheel at y_w = {table.y_w[k]:.3f} mm, contact "
                    f"{res.j[i]}: {res.row['bem_status'][i]}"
                )
            x, eta, p = field_.x, field_.y, field_.pressure
        else:
            kp = res.kp
            if kp is None:
                raise StressError(f"Kik-Piotrowski gave no solution for the {side} wheel at y_w = {y_w} mm")
            xl = kp.half_length[q]
            on = np.flatnonzero(xl > 0.0)
            eta = res.eta[on[0] - 1 : on[-1] + 2]
            xmax = float(xl.max())
            x = grid * np.arange(-int(np.ceil(xmax / grid)) - 1, int(np.ceil(xmax / grid)) + 2)
            p = kp.pressure(q, x)[:, on[0] - 1 : on[-1] + 2]
        q += 1
        (Y0, Z0), (tY, tZ) = lg.origin, lg.tangent
        out.append(
            PressureMap(
                model=model,
                y_w=float(table.y_w[k]),
                side=side,
                contact=int(res.j[i]),
                x=x,
                eta=eta,
                pressure=p,
                normal_force=float(N[i]),
                Y=Y0 + tY * eta,
                Z=Z0 + tZ * eta,
            )
        )
    return tuple(out)
