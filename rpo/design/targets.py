"""Design targets: the rolling radius difference ΔR*(y_w) and the rail contact band.

Each target is a frozen dataclass with a small vector of named parameters. It
evaluates itself in numpy (:meth:`evaluate`) and as a CasADi ``SX``
expression of *symbolic* parameters (:meth:`expression`), so that the DAE of
:mod:`rpo.design.dae` — and an NLP built on it — can differentiate through the
target parameters.  Both forms use the same formula (parametric targets) or
the same not-a-knot cubic spline (sampled targets: ``ca.interpolant(...,
"bspline")`` with parametric coefficients equals ``scipy``'s ``CubicSpline``).

Sign conventions are those of ``docs/conventions.md``: ``y_w > 0`` toward the
left rail, ``ΔR = r_left - r_right``, rail contact position ``u`` = lateral
coordinate in the rail's profile frame (+ toward the gauge side).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.interpolate import BSpline, CubicSpline, make_smoothing_spline

from rpo.errors import SolveError

__all__ = [
    "ParametricRRD",
    "SplineRRD",
    "ParametricBand",
    "SplineBand",
    "ShareBand",
    "FollowBand",
    "RRDTarget",
    "BandTarget",
    "reshape_rrd",
    "smoothstep5",
    "UniformSpline",
]


def smoothstep5(t):
    """Quintic smoothstep ``6t^5 - 15t^4 + 10t^3`` on ``[0, 1]`` (0 and 1 with zero 1st/2nd derivatives).

    Works on numpy arrays (clipped to ``[0, 1]``); used for windows and splice tapers.
    """
    t = np.clip(t, 0.0, 1.0)
    return t * t * t * (10.0 + t * (-15.0 + 6.0 * t))


# -- rolling radius difference ---------------------------------------------------------------------


@dataclass(frozen=True)
class ParametricRRD:
    """A smooth monotone target ΔR*(y_w) from a few named parameters.

    Parameters
    ----------
    conicity : float
        Half-slope of ΔR* near the centre, ``ΔR* = 2 conicity y_w`` for
        ``|y_w| <= onset`` (the equivalent conicity of small amplitudes) [-].
    onset : float
        Displacement where the steeper rise toward flange-root contact starts [mm].
    delta_r_end : float
        ``ΔR*(y_end)`` [mm].
    delta_r_end_negative : float or None
        ``-ΔR*(-y_end)`` [mm]; ``None`` = ``delta_r_end`` (an odd, symmetric target).
    y_end : float
        End of the design range (the same on both sides) [mm].
    ramp_power : float or None
        Exponent ``n >= 3`` of the ramp; ``None`` = 3 (the cubic). A higher power
        keeps ΔR* low longer and makes it rise steeply near ``y_end``, which is
        what a contact running up the flange root needs (its radius must grow
        faster than the wheel material moves across the rail, see
        ``docs/inverse_design.md`` section 11).

    Notes
    -----
    For ``t = |y_w|``::

        ΔR*(y_w) = 2 λ y_w + sign(y_w) A_± ((t - t_on)_+ / (y_end - t_on))^n,
        A_± = ΔR_end,± - 2 λ y_end

    The ramp has zero value, slope and curvature at the onset (``n >= 3``), so
    ΔR* is C2 everywhere (C∞ except at ``±onset``), strictly increasing if
    ``λ > 0`` and ``A_± >= 0``, and exactly linear (equivalent conicity ``λ``
    by every method) for amplitudes up to the onset.
    """

    conicity: float = 0.06
    onset: float = 4.0
    delta_r_end: float = 4.0
    delta_r_end_negative: float | None = None
    y_end: float = 12.0
    ramp_power: float | None = None

    @property
    def names(self) -> tuple[str, ...]:
        """Parameter names (``ramp_power`` only when it is set)."""
        base = ("conicity", "onset", "delta_r_end", "delta_r_end_negative", "y_end")
        return base if self.ramp_power is None else (*base, "ramp_power")

    def __post_init__(self) -> None:
        if not 0.0 < self.conicity < 1.0:
            raise SolveError(
                "target", f"RRD conicity = {self.conicity}; expected 0 < conicity < 1 (typically 0.05-0.08)"
            )
        if not 0.0 <= self.onset < self.y_end:
            raise SolveError("target", f"RRD onset = {self.onset} mm must lie in [0, y_end = {self.y_end}) mm")
        if self.ramp_power is not None and not self.ramp_power >= 3.0:
            raise SolveError("target", f"RRD ramp_power = {self.ramp_power}; expected >= 3 (C2 at the onset)")
        for name, end in (("delta_r_end", self.delta_r_end), ("delta_r_end_negative", self.neg)):
            if end < 2.0 * self.conicity * self.y_end:
                raise SolveError(
                    "target",
                    f"RRD {name} = {end:.4g} mm is below the linear part 2*conicity*y_end = "
                    f"{2 * self.conicity * self.y_end:.4g} mm: the target would not be monotone",
                )

    @property
    def neg(self) -> float:
        """``-ΔR*(-y_end)`` [mm]."""
        return self.delta_r_end if self.delta_r_end_negative is None else self.delta_r_end_negative

    @property
    def key(self) -> tuple:
        """Structure key (the expression graph does not depend on the parameter values)."""
        return ("ParametricRRD",) if self.ramp_power is None else ("ParametricRRD", "ramp_power")

    def values(self) -> np.ndarray:
        """Parameter vector in the order of :attr:`names`."""
        v = [self.conicity, self.onset, self.delta_r_end, self.neg, self.y_end]
        return np.array(v if self.ramp_power is None else [*v, self.ramp_power])

    @staticmethod
    def _formula(y, p, xp):
        lam, t_on, end_p, end_n, y_end = (p[i] for i in range(5))
        n = p[5] if (p.shape[0] if xp is np else p.numel()) > 5 else 3.0
        t = xp.fabs(y) if xp is ca else np.abs(y)
        ramp_arg = (t - t_on) / (y_end - t_on)
        ramp = xp.fmax(ramp_arg, 0.0) ** n if xp is ca else np.maximum(ramp_arg, 0.0) ** n
        amp = (end_p - 2 * lam * y_end) * (y >= 0) + (end_n - 2 * lam * y_end) * (y < 0)
        sgn = xp.sign(y) if xp is ca else np.sign(y)
        return 2 * lam * y + sgn * amp * ramp

    def evaluate(self, y_w, params: np.ndarray | None = None) -> np.ndarray:
        """ΔR*(y_w) [mm] (numpy)."""
        p = self.values() if params is None else np.asarray(params, dtype=float)
        return self._formula(np.asarray(y_w, dtype=float), p, np)

    def expression(self, y_w: ca.SX, params: ca.SX) -> ca.SX:
        """ΔR*(y_w) as a CasADi expression of symbolic parameters [mm]."""
        return self._formula(y_w, params, ca)


@dataclass(frozen=True)
class SplineRRD:
    """A target ΔR*(y_w) from samples: the not-a-knot cubic spline through them on a uniform grid (C2).

    The parameters are the spline's B-spline coefficients (``n + 2`` for ``n``
    samples), so an NLP can move the target freely and smoothly.

    Parameters
    ----------
    y_w : array_like
        Uniform, increasing grid [mm] (use :meth:`from_samples` for other data).
    delta_r : array_like
        ΔR* at the grid points [mm].
    """

    y_w: np.ndarray
    delta_r: np.ndarray

    def __post_init__(self) -> None:
        spline = UniformSpline.fit(self.y_w, self.delta_r, "sampled RRD target")
        object.__setattr__(self, "y_w", spline.grid)
        object.__setattr__(self, "delta_r", np.array(self.delta_r, dtype=float))
        object.__setattr__(self, "_spline", spline)

    @classmethod
    def from_samples(cls, y_w: np.ndarray, delta_r: np.ndarray, step: float = 0.1) -> SplineRRD:
        """Resample arbitrary (increasing) samples onto a uniform grid of spacing ``step`` [mm]."""
        y, d = np.asarray(y_w, dtype=float), np.asarray(delta_r, dtype=float)
        grid = np.arange(y[0], y[-1] + 1e-9, step)
        return cls(grid, CubicSpline(y, d)(grid))

    @property
    def names(self) -> tuple[str, ...]:
        """One parameter per B-spline coefficient."""
        return tuple(f"coef[{k}]" for k in range(self._spline.coef.size))

    @property
    def key(self) -> tuple:
        """Structure key: the grid."""
        return ("SplineRRD", self._spline.key)

    @property
    def y_end(self) -> float:
        """Largest |y_w| covered on both sides [mm]."""
        return float(min(-self.y_w[0], self.y_w[-1]))

    def values(self) -> np.ndarray:
        """Parameter vector (B-spline coefficients) [mm]."""
        return self._spline.coef.copy()

    def evaluate(self, y_w, params: np.ndarray | None = None, nu: int = 0) -> np.ndarray:
        """ΔR*(y_w) or its ``nu``-th derivative (numpy) [mm]."""
        return self._spline.evaluate(y_w, params, nu)

    def expression(self, y_w: ca.SX, params: ca.SX) -> ca.SX:
        """ΔR*(y_w) as a CasADi expression of the symbolic coefficients [mm]."""
        return self._spline.expression(y_w, params)


RRDTarget = ParametricRRD | SplineRRD


def reshape_rrd(
    y_w: np.ndarray,
    delta_r: np.ndarray,
    conicity: float | None = None,
    window: tuple[float, float] = (3.0, 6.0),
    scale_outer: float = 1.0,
    smoothing: float | None = None,
    symmetrise: bool = False,
    step: float = 0.1,
) -> SplineRRD:
    """A target made by reshaping the RRD of the current pair.

    Parameters
    ----------
    y_w, delta_r : array_like
        Current RRD (e.g. ``table.y_w, table.delta_r`` of a forward sweep) [mm].
    conicity : float, optional
        New half-slope at the centre [-]; ``None`` keeps the current one.
    window : (float, float)
        The central slope is changed fully for ``|y_w| <= window[0]`` and not at
        all beyond ``window[1]`` (quintic blend between) [mm].
    scale_outer : float
        Factor on the part of ΔR beyond the window (e.g. 1.2 for more curving) [-].
    smoothing : float, optional
        Regularisation ``lam`` of ``scipy.interpolate.make_smoothing_spline``
        applied to the data first (measured or jumpy RRD); ``None`` = interpolate.
    symmetrise : bool
        Replace ΔR by its odd part ``(ΔR(y) - ΔR(-y)) / 2`` (symmetric pair).
    step : float
        Grid step of the returned target [mm].

    Returns
    -------
    SplineRRD

    Raises
    ------
    SolveError
        ``stage="target"`` if the reshaped RRD is not strictly increasing.

    Notes
    -----
    With ``s`` the smoothed RRD, ``k0 = s'(0)`` and the blend ``b(y) = 1 -
    S5((|y| - w0)/(w1 - w0))``::

        ΔR*(y) = s(0) + b(y) [s(y) - s(0) + (2 λ - k0) y] + (1 - b(y)) scale_outer [s(y) - s(0)]
    """
    y = np.asarray(y_w, dtype=float)
    d = np.asarray(delta_r, dtype=float)
    ok = np.isfinite(y) & np.isfinite(d)
    y, d = y[ok], d[ok]
    order = np.argsort(y)
    y, d = y[order], d[order]
    if symmetrise:
        d = 0.5 * (d - np.interp(-y, y, d))
    s = make_smoothing_spline(y, d, lam=smoothing) if smoothing is not None else CubicSpline(y, d)
    y_end = float(min(-y[0], y[-1]))
    grid = np.round(np.arange(-y_end, y_end + 0.5 * step, step), 10)
    sg = s(grid)
    s0 = float(s(0.0))
    k0 = float(s(0.0, 1))
    lam = 0.5 * k0 if conicity is None else conicity
    w0, w1 = window
    blend = 1.0 - smoothstep5((np.abs(grid) - w0) / (w1 - w0))
    out = s0 + blend * (sg - s0 + (2 * lam - k0) * grid) + (1 - blend) * scale_outer * (sg - s0)
    target = SplineRRD(grid, out)
    fine = np.linspace(grid[0], grid[-1], 20 * grid.size)
    require_increasing(fine, target.evaluate(fine, nu=1), "reshaped RRD", "smooth the data or change conicity/window")
    return target


def require_increasing(y_w: np.ndarray, slope: np.ndarray, what: str, hint: str) -> None:
    """Refuse a target ΔR* that is not strictly increasing (no single-point contact can give it).

    Raises
    ------
    SolveError
        ``stage="target"``, naming the first ``y_w`` [mm] where ``slope <= 0`` and ``hint``.
    """
    if np.any(slope <= 0):
        k = int(np.argmax(slope <= 0))
        raise SolveError("target", f"{what} is not increasing at y_w = {y_w[k]:.2f} mm (slope {slope[k]:.3g}); {hint}")


# -- contact band -----------------------------------------------------------------------------------


@dataclass(frozen=True)
class ParametricBand:
    """Target rail contact band: the gauge-ward travel of the contact on each rail.

    The left rail's band is prescribed for ``y_w >= 0`` and the right rail's
    for ``y_w <= 0`` (the wheel moving toward that rail); the other halves
    follow from ΔR* (see ``docs/inverse_design.md``).

    Parameters
    ----------
    centre : float
        Contact position on the left rail at ``y_w = 0`` [mm] (rail frame,
        + toward gauge). The right rail's centre position follows from ΔR*(0)
        and the roll at the centre (equal to ``centre`` for a symmetric pair).
    width : float or None
        Gauge-ward travel of the contact at ``|y_w| = y_end`` [mm]. ``None``: a
        linear band ``Δu = b |y_w|`` (uniformly spread contact points).
    y_end : float
        End of the design range [mm].
    centre_slope : float or None
        ``du/d|y_w|`` at the centre [-]. ``None``: the "natural" slope that makes
        the designed rail C2 where the two integration branches meet (computed
        by :func:`rpo.design.integrate.natural_band_slopes`).
    width_right, centre_slope_right : float or None
        Right-rail values; ``None`` = as the left (a symmetric design).

    Notes
    -----
    For ``t = |y_w|``, ``Δu(t) = b t + (w - b y_end) (t / y_end)^2``: C∞,
    ``Δu(y_end) = w``, monotone if ``0 < b <= 2 w / y_end``; ``w = b y_end``
    (``width=None``) spreads the contact points uniformly. The width is
    limited by ΔR*: the prescribed wheel's radius must grow more slowly than
    ΔR*, otherwise the other rail's contact turns back (reported as
    ``SolveError(stage="target")``).
    """

    centre: float = 0.0
    width: float | None = None
    y_end: float = 12.0
    centre_slope: float | None = None
    width_right: float | None = None
    centre_slope_right: float | None = None

    names = ("centre", "width_left", "width_right", "y_end", "slope_left", "slope_right")

    def __post_init__(self) -> None:
        for w in (self.width, self.width_right):
            if w is not None and not w > 0:
                raise SolveError("target", f"contact band width must be > 0 mm (got {w})")
        if not self.y_end > 0:
            raise SolveError("target", f"contact band y_end = {self.y_end} mm must be > 0")

    @property
    def key(self) -> tuple:
        """Structure key."""
        return ("ParametricBand",)

    def values(self, slopes: tuple[float, float] | None = None) -> np.ndarray:
        """Parameter vector; ``slopes`` = centre slopes (left, right), default the given ones or 1 [mm, -]."""
        if slopes is None:
            bl = 1.0 if self.centre_slope is None else self.centre_slope
            br = bl if self.centre_slope_right is None else self.centre_slope_right
        else:
            bl, br = slopes
        wl = bl * self.y_end if self.width is None else self.width
        if self.width_right is not None:
            wr = self.width_right
        else:
            wr = br * self.y_end if self.width is None else self.width
        return np.array([self.centre, wl, wr, self.y_end, bl, br])

    @staticmethod
    def _delta(t, w, y_end, b):
        return b * t + (w - b * y_end) * (t / y_end) ** 2

    def centre_value(self, params: np.ndarray | None = None):
        """Left contact position at ``y_w = 0`` [mm]."""
        p = self.values() if params is None else params
        return p[0]

    def delta_left(self, y_w, params=None):
        """Gauge-ward travel on the left rail for ``y_w >= 0`` [mm] (numpy or SX)."""
        p = self.values() if params is None else params
        return self._delta(y_w, p[1], p[3], p[4])

    def delta_right(self, y_w, params=None):
        """Gauge-ward travel on the right rail for ``y_w <= 0`` [mm] (numpy or SX)."""
        p = self.values() if params is None else params
        return self._delta(-y_w, p[2], p[3], p[5])


@dataclass(frozen=True)
class ShareBand:
    """Contact band given by the share of ΔR* taken by the wheel moving toward its rail.

    On the branch ``y_w >= 0`` the left wheel's rolling radius grows by
    ``θ(|y_w|) (ΔR*(y_w) - ΔR*(0))`` and the right wheel's shrinks by the rest;
    on ``y_w <= 0`` the roles swap. The rail contact positions (the light
    bands) follow; both wheels' radii are monotone by construction for
    ``0 < θ < 1``, which makes this the robust way to spread the contact
    "as uniformly as the RRD allows".

    Parameters
    ----------
    centre : float
        Contact position on the left rail at ``y_w = 0`` [mm].
    share_centre : float
        ``θ(0)`` [-]; 1/2 makes the rails C2 at the centre (equal radius
        rates on both branches).
    share_end : float
        ``θ(y_end)`` [-]; toward 1 the field-side contact moves less.
    y_end : float
        End of the design range [mm].
    drop_max : float or None
        Bound on the radius drop of the *other* wheel (the one moving away from
        its rail) [mm]. ``None``: that wheel gives up ``(1 - θ) ΔΔR*`` (unbounded).
        Needed when ΔR* reaches flange-root values (several mm): the wheel
        moving away from its rail runs on its tread, whose radius can only drop
        a few tenths of a mm (1:40 over ~12 mm), so it must not be asked for
        ``(1 - θ)`` of a 10 mm ΔR*.

    Notes
    -----
    ``θ(t) = θ0 + (θ1 - θ0) S5(t / y_end)`` with the quintic smoothstep ``S5``
    (``S5 ~ 10 t^3`` at 0, so ``θ`` is C2 in ``y_w``). The other wheel's drop is
    ``D = (1 - θ) ΔΔR*`` or, with ``drop_max``,
    ``D = D_max tanh((1 - θ) ΔΔR* / D_max)`` (C∞, odd, equal to the unbounded
    form to first order); the wheel moving toward its rail takes the rest,
    ``ΔΔR* - D``. Both radii stay monotone as long as ``θ`` varies slowly
    (``d(1-θ)ΔΔR*/dt >= 0``), whatever ``D_max``.
    """

    centre: float = 0.0
    share_centre: float = 0.5
    share_end: float = 0.8
    y_end: float = 12.0
    drop_max: float | None = None

    def __post_init__(self) -> None:
        for name in ("share_centre", "share_end"):
            v = getattr(self, name)
            if not 0.0 < v < 1.0:
                raise SolveError("target", f"band {name} = {v}; expected a share strictly between 0 and 1")
        if not self.y_end > 0:
            raise SolveError("target", f"band y_end = {self.y_end} mm must be > 0")
        if self.drop_max is not None and not self.drop_max > 0:
            raise SolveError("target", f"band drop_max = {self.drop_max} mm must be > 0")

    @property
    def names(self) -> tuple[str, ...]:
        """Parameter names (``drop_max`` only when it is set)."""
        base = ("centre", "share_centre", "share_end", "y_end")
        return base if self.drop_max is None else (*base, "drop_max")

    @property
    def key(self) -> tuple:
        """Structure key."""
        return ("ShareBand",) if self.drop_max is None else ("ShareBand", "drop_max")

    def values(self, slopes: tuple[float, float] | None = None) -> np.ndarray:
        """Parameter vector."""
        v = [self.centre, self.share_centre, self.share_end, self.y_end]
        return np.array(v if self.drop_max is None else [*v, self.drop_max])

    def rise(self, y_w, d_rrd, params=None):
        """Radius rise of the wheel moving toward its rail, ``ΔΔR* - D`` (signed like ``ΔΔR*``) [mm].

        ``d_rrd`` is ``ΔΔR* = ΔR*(y_w) - ΔR*(0)`` [mm] (numpy or SX).
        """
        p = self.values() if params is None else params
        follow = (1.0 - self.share(y_w, p)) * d_rrd
        if self.drop_max is None:
            return d_rrd - follow
        tanh = ca.tanh if isinstance(follow, (ca.SX, ca.MX)) else np.tanh
        return d_rrd - p[4] * tanh(follow / p[4])

    def centre_value(self, params: np.ndarray | None = None):
        """Left contact position at ``y_w = 0`` [mm]."""
        p = self.values() if params is None else params
        return p[0]

    def share(self, y_w, params=None):
        """``θ(|y_w|)`` [-] (numpy or SX)."""
        p = self.values() if params is None else params
        t = (ca.fabs(y_w) if isinstance(y_w, (ca.SX, ca.MX)) else np.abs(y_w)) / p[3]
        return p[1] + (p[2] - p[1]) * t * t * t * (10.0 + t * (-15.0 + 6.0 * t))


@dataclass(frozen=True)
class FollowBand:
    """Contact band given by the travel of the contact on the rail the wheelset moves *away* from.

    On the branch ``y_w >= 0`` the right rail's contact moves field-ward by
    ``Δu(|y_w|)``; ΔR* then fixes the left (flange-side) wheel's contact, which
    runs from the tread over the throat toward the flange root, and the left
    rail's gauge corner is traced. On ``y_w <= 0`` the roles swap. This is how a
    real wheelset moves: the wheel moving away from its rail keeps its contact
    almost stationary near the crown while the other climbs its rail's gauge
    corner, so it is the band form for a design range that reaches flange-root
    values of ΔR* (the share bands would send the follow-side contact far onto
    the field side).

    Parameters
    ----------
    centre : float
        Contact position on the left rail at ``y_w = 0`` [mm].
    rate : float
        Field-ward speed ``-du/d|y_w|`` of the followed contact at the centre [-].
    travel : float or None
        Field-ward travel at ``|y_w| = y_end`` [mm]; ``None`` = ``rate * y_end`` (uniform).
        Not with ``rate_end``.
    y_end : float
        End of the design range [mm].
    rate_end : float or None
        Field-ward speed after the knee [-]. ``None``: the quadratic travel below.
    knee : float or None
        ``|y_w|`` where the speed starts to change from ``rate`` to ``rate_end`` [mm]
        (with ``rate_end``; default ``y_end / 4``).
    knee_width : float
        Length of the change [mm] (with ``rate_end``).

    Notes
    -----
    Without ``rate_end``: ``Δu(t) = a t + (W - a y_end)(t / y_end)^2`` (the form of
    :class:`ParametricBand`): C∞, monotone for ``0 < a <= 2 W / y_end``.

    With ``rate_end``: the speed is ``a`` up to the knee ``t_k`` and ``a_e`` beyond
    ``t_k + w``, joined by the quintic smoothstep ``S``:
    ``du/dt = a_e + (a - a_e)(1 - S((t - t_k)/w))``, so
    ``Δu(t) = a_e t + (a - a_e)(min(t, t_k) + w (x - P(x)))`` with
    ``x = clip((t - t_k)/w, 0, 1)`` and ``P(x) = x^6 - 3x^5 + 5x^4/2`` (``∫S``):
    C3, monotone for ``a, a_e > 0``. This is the physical band of a wheel whose
    tread ends in a straight (conical) part, as LMA's 1:40 line beyond -4.25 mm:
    while the followed contact runs on the curved tread its rail contact may move
    (``a`` ~ the other contact's rate keeps the rails C2 at the centre), but once
    it runs on the cone the contact angle only changes with the roll, and a rail
    contact still moving at ``a`` would need a rail as flat as the cone --
    a conformal, load-sensitive contact. The rail's curvature at the followed
    contact is ``(d roll / d y_w) / a_e``: ``a_e`` ~ 0.04 gives the R300 of a new
    crown (``docs/inverse_design.md`` section 3).

    Index 1 needs a nonzero profile slope of the *flange-side* wheel (always true
    on a coned or worn tread). The rails are C1 at the centre, and C2 iff ``rate``
    equals the rate at which ΔR* moves the other contact (the symmetric choice).
    """

    centre: float = 0.0
    rate: float = 0.2
    travel: float | None = None
    y_end: float = 12.0
    rate_end: float | None = None
    knee: float | None = None
    knee_width: float = 1.0

    @property
    def names(self) -> tuple[str, ...]:
        """Parameter names: with ``rate_end`` the knee's replace ``travel``."""
        if self.rate_end is None:
            return ("centre", "rate", "travel", "y_end")
        return ("centre", "rate", "y_end", "rate_end", "knee", "knee_width")

    def __post_init__(self) -> None:
        # each check only uses what the checks before it have accepted (y_end, then the rates, then the knee)
        if not self.y_end > 0:
            raise SolveError("target", f"band y_end = {self.y_end} mm must be > 0")
        if not self.rate > 0:
            raise SolveError("target", f"follow band rate = {self.rate}; expected > 0 (the contact moves field-ward)")
        if self.rate_end is not None:
            if not self.rate_end > 0:
                raise SolveError("target", f"follow band rate_end = {self.rate_end}; expected > 0")
            if self.travel is not None:
                raise SolveError("target", "follow band: give either travel or rate_end, not both")
            if not self.knee_width > 0:
                raise SolveError("target", f"follow band knee_width = {self.knee_width} mm; expected > 0")
            if not (0 <= self.knee_value and self.knee_value + self.knee_width <= self.y_end + 1e-9):
                raise SolveError(
                    "target",
                    f"follow band knee = {self.knee_value} mm, knee_width = {self.knee_width} mm: "
                    f"expected 0 <= knee and knee + knee_width <= y_end = {self.y_end} mm",
                )
        if self.travel is not None and not 0 < self.travel <= 2 * self.rate * self.y_end:
            raise SolveError(
                "target",
                f"follow band travel = {self.travel} mm; expected 0 < travel <= 2 rate y_end = "
                f"{2 * self.rate * self.y_end:.3g} mm (else the contact turns back)",
            )

    @property
    def knee_value(self) -> float:
        """The knee ``|y_w|`` [mm] (default ``y_end / 4``)."""
        return 0.25 * self.y_end if self.knee is None else self.knee

    @property
    def key(self) -> tuple:
        """Structure key."""
        return ("FollowBand",) if self.rate_end is None else ("FollowBand", "knee")

    def values(self, slopes: tuple[float, float] | None = None) -> np.ndarray:
        """Parameter vector in the order of :attr:`names`."""
        if self.rate_end is None:
            w = self.rate * self.y_end if self.travel is None else self.travel
            return np.array([self.centre, self.rate, w, self.y_end])
        return np.array([self.centre, self.rate, self.y_end, self.rate_end, self.knee_value, self.knee_width])

    def centre_value(self, params: np.ndarray | None = None):
        """Left contact position at ``y_w = 0`` [mm]."""
        p = self.values() if params is None else params
        return p[0]

    def travel_at(self, y_w, params=None):
        """Field-ward travel ``Δu(|y_w|)`` of the followed contact [mm] (numpy or SX)."""
        p = self.values() if params is None else params
        symbolic = isinstance(y_w, (ca.SX, ca.MX)) or isinstance(p, (ca.SX, ca.MX))
        t = ca.fabs(y_w) if symbolic else np.abs(y_w)
        if self.rate_end is None:
            return ParametricBand._delta(t, p[2], p[3], p[1])
        a, a_end, knee, width = p[1], p[3], p[4], p[5]
        lo, hi = (ca.fmin, ca.fmax) if symbolic else (np.minimum, np.maximum)
        x = lo(hi((t - knee) / width, 0.0), 1.0)
        integral = x * (1.0 - x**3 * (2.5 + x * (-3.0 + x)))  # x - P(x), P = ∫ smoothstep5
        return a_end * t + (a - a_end) * (lo(t, knee) + width * integral)


@dataclass(frozen=True)
class SplineBand:
    """Target contact band from samples (e.g. the band of a known pair, for a round trip).

    Parameters
    ----------
    y_w_left, u_left : array_like
        Left-rail contact position ``u_L`` on a uniform grid covering ``[0, y_end]`` [mm].
    y_w_right, u_right : array_like
        Right-rail contact position ``u_R`` on a uniform grid covering ``[-y_end, 0]`` [mm].
        Only its travel ``u_R(y_w) - u_R(0)`` is used: the centre value
        follows from ΔR*(0).

    Notes
    -----
    Each side is a not-a-knot cubic spline (:class:`UniformSpline`); the
    parameters are the B-spline coefficients, left then right.
    """

    y_w_left: np.ndarray
    u_left: np.ndarray
    y_w_right: np.ndarray
    u_right: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "_left", UniformSpline.fit(self.y_w_left, self.u_left, "left band"))
        object.__setattr__(self, "_right", UniformSpline.fit(self.y_w_right, self.u_right, "right band"))

    @property
    def names(self) -> tuple[str, ...]:
        """Parameters: the left then the right B-spline coefficients."""
        return tuple(f"left.coef[{k}]" for k in range(self._left.coef.size)) + tuple(
            f"right.coef[{k}]" for k in range(self._right.coef.size)
        )

    @property
    def key(self) -> tuple:
        """Structure key: both grids."""
        return ("SplineBand", self._left.key, self._right.key)

    def values(self, slopes: tuple[float, float] | None = None) -> np.ndarray:
        """Parameter vector [mm]."""
        return np.concatenate([self._left.coef, self._right.coef])

    def _split(self, params):
        n = self._left.coef.size
        return params[:n], params[n:]

    def centre_value(self, params=None):
        """Left contact position at ``y_w = 0`` [mm]."""
        pl, _ = self._split(self.values() if params is None else params)
        return self._left.any(0.0, pl)

    def delta_left(self, y_w, params=None):
        """Travel ``u_L(y_w) - u_L(0)`` [mm] (numpy or SX)."""
        pl, _ = self._split(self.values() if params is None else params)
        return self._left.any(y_w, pl) - self._left.any(0.0, pl)

    def delta_right(self, y_w, params=None):
        """Travel ``u_R(y_w) - u_R(0)`` [mm] (numpy or SX)."""
        _, pr = self._split(self.values() if params is None else params)
        return self._right.any(y_w, pr) - self._right.any(0.0, pr)


BandTarget = ParametricBand | SplineBand | ShareBand | FollowBand


@dataclass(frozen=True)
class UniformSpline:
    """Not-a-knot cubic interpolant on a uniform grid, as a uniform B-spline with free coefficients.

    ``f(x) = sum_j c_(i+j) b_j(u)``, ``i = floor((x - x0)/h)`` (clamped to the
    end intervals, which extrapolate), ``u = (x - x0)/h - i``, with the uniform
    cubic B-spline blending functions ``b_j``. The coefficients ``c`` (``n + 2``)
    interpolate the samples and make the third derivative continuous at the
    second and last-but-one grid points (the not-a-knot condition), so the
    spline equals ``scipy.interpolate.CubicSpline(grid, values)``.

    The CasADi form gathers the four active coefficients with a parametric
    *linear* interpolant evaluated at integers (exact), so it is a cheap SX
    graph that is differentiable in ``x`` and ``c``; the numpy form is
    ``scipy.interpolate.BSpline`` with the same knots.
    """

    x0: float
    h: float
    n: int
    coef: np.ndarray

    @classmethod
    def fit(cls, grid: np.ndarray, values: np.ndarray, what: str) -> UniformSpline:
        """Fit to samples on a uniform grid; ``SolveError(stage="target")`` if the data are unusable."""
        x = np.array(grid, dtype=float).ravel()
        v = np.array(values, dtype=float).ravel()
        if x.size != v.size or x.size < 6 or not np.all(np.isfinite(v)):
            raise SolveError("target", f"{what}: need >= 6 finite samples (got {x.size} grid points, {v.size} values)")
        h = (x[-1] - x[0]) / (x.size - 1)
        if not h > 0 or np.max(np.abs(np.diff(x) - h)) > 1e-6 * h:
            raise SolveError("target", f"{what}: the grid must be uniform and increasing (use from_samples)")
        n = x.size
        A = np.zeros((n + 2, n + 2))
        for k in range(n):
            A[k, k : k + 3] = (1.0 / 6.0, 4.0 / 6.0, 1.0 / 6.0)
        A[n, 0:5] = (1.0, -4.0, 6.0, -4.0, 1.0)
        A[n + 1, n - 3 : n + 2] = (1.0, -4.0, 6.0, -4.0, 1.0)
        coef = np.linalg.solve(A, np.concatenate([v, [0.0, 0.0]]))
        coef.setflags(write=False)
        return cls(float(x[0]), float(h), n, coef)

    @property
    def grid(self) -> np.ndarray:
        """The sample grid [mm]."""
        g = self.x0 + self.h * np.arange(self.n)
        g.setflags(write=False)
        return g

    @property
    def key(self) -> tuple:
        """Structure key."""
        return (self.x0, self.h, self.n)

    def evaluate(self, x, coef: np.ndarray | None = None, nu: int = 0) -> np.ndarray:
        """Value or ``nu``-th derivative (numpy)."""
        c = self.coef if coef is None else np.asarray(coef, dtype=float)
        knots = self.x0 + self.h * (np.arange(self.n + 6) - 3.0)
        return BSpline(knots, c, 3, extrapolate=True)(np.asarray(x, dtype=float), nu)

    def expression(self, x, coef) -> ca.SX:
        """Value as a CasADi expression (``x`` and ``coef`` may be symbolic)."""
        return _uniform_bspline(self.x0, self.h, self.n)(x, coef)

    def any(self, x, coef):
        """Numpy for numeric ``x`` and ``coef``, CasADi otherwise."""
        if isinstance(x, (ca.SX, ca.MX)) or isinstance(coef, (ca.SX, ca.MX)):
            return self.expression(x, coef)
        return self.evaluate(x, coef)


_SPLINES: dict[tuple[float, float, int], ca.Function] = {}


def _uniform_bspline(x0: float, h: float, n: int) -> ca.Function:
    """``(x, c) -> f`` of :class:`UniformSpline`, built once per grid."""
    key = (x0, h, n)
    if key not in _SPLINES:
        gather = ca.interpolant(f"gather_{n + 2}", "linear", [np.arange(n + 2, dtype=float).tolist()], 1)
        x = ca.SX.sym("x")
        c = ca.SX.sym("c", n + 2)
        s = (x - x0) / h
        i = ca.fmin(ca.fmax(ca.floor(s), 0.0), n - 2.0)
        u = s - i
        b = (
            (1 - u) ** 3 / 6,
            (3 * u**3 - 6 * u**2 + 4) / 6,
            (-3 * u**3 + 3 * u**2 + 3 * u + 1) / 6,
            u**3 / 6,
        )
        f = sum(gather(i + j, c) * b[j] for j in range(4))
        _SPLINES[key] = ca.Function("uniform_cubic_bspline", [x, c], [f], ["x", "coef"], ["f"])
    return _SPLINES[key]
