"""Track input of the dynamics: curvature and cant along the track, and seeded random irregularities.

Positions ``x`` along the track are in mm (the YAML and the CSV output use m).  Curvature ``kappa``
[1/mm] is positive for a curve to the left (toward ``+Y``); the cant angle ``theta`` [rad] has the sign
of the curvature it compensates (the outer rail raised), so that the cant deficiency acceleration is
``a_nc = V^2 kappa - g theta``.

Irregularities follow the "German" track spectra (low and high level) used for high-speed lines, as
published in ORE/ERRI B176 and reproduced e.g. by W. Zhai, *Vehicle-Track Coupled Dynamics*,
Springer 2020, ch. 3 (one-sided PSDs, ``Omega`` in rad/m)::

    alignment   S_a(W) = A_a Wc^2 / ((W^2 + Wr^2)(W^2 + Wc^2))                [m^2/(rad/m)]
    cross level S_c(W) = (A_v / b^2) Wc^2 W^2 / ((W^2 + Wr^2)(W^2 + Wc^2)(W^2 + Ws^2))  [rad^2/(rad/m)]

with ``Wc = 0.8246``, ``Wr = 0.0206``, ``Ws = 0.4380`` rad/m, ``b = 0.75`` m, and ``A_a = 2.119e-7``,
``A_v = 4.032e-7`` m rad (low level) or ``6.125e-7``, ``10.80e-7`` (high level).  A realisation is a sum
of cosines with the spectrum's amplitudes and seeded random phases over wavelengths 1-120 m, sampled
every 100 mm with its exact derivatives and interpolated by C2 quintic Hermite polynomials (a merely
piecewise-linear input would put a kink in the equations every 100 mm of track and cut the explicit
integrator's steps by a factor of about six).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import Literal

import numpy as np

from rpo.errors import RpoError

__all__ = [
    "Chord",
    "IrregularityLevel",
    "LayoutStack",
    "TrackLayout",
    "TrackState",
    "chord",
    "curve_layout",
    "irregularities",
]

IrregularityLevel = Literal["none", "low", "high"]
_SPECTRA = {"low": (2.119e-7, 4.032e-7), "high": (6.125e-7, 10.80e-7)}
_WC, _WR, _WS, _HALF_GAUGE_M = 0.8246, 0.0206, 0.4380, 0.75
#: wavelength band of the synthesised irregularities [m] and the number of harmonics
_LAMBDA = (1.0, 120.0)
_HARMONICS = 2000
#: sampling of the irregularity tables [mm]
_STEP = 100.0


def irregularities(
    length: float, level: IrregularityLevel, seed: int, scale: float = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    """A seeded realisation of lateral alignment and cross level along ``0..length`` [mm].

    Returns
    -------
    x : ndarray
        Positions, every 100 mm [mm].
    values : ndarray, shape (2, 3, x.size)
        Alignment [mm] (lateral displacement of the track centre line, + toward the left rail) and cross
        level [rad] (+ when the left rail is higher), each with its first and second derivative along ``x``
        (exact, from the sum of cosines) for C2 quintic Hermite interpolation between the samples.
    """
    x = np.arange(0.0, length + 2 * _STEP, _STEP)
    out = np.zeros((2, 3, x.size))
    if level == "none" or scale == 0.0:
        return x, out
    if level not in _SPECTRA:
        raise RpoError(f"irregularity level {level!r}: expected none, low or high")
    A_a, A_v = _SPECTRA[level]
    W = np.linspace(2 * np.pi / _LAMBDA[1], 2 * np.pi / _LAMBDA[0], _HARMONICS)
    dW = W[1] - W[0]
    Sa = A_a * _WC**2 / ((W**2 + _WR**2) * (W**2 + _WC**2))
    Sc = (A_v / _HALF_GAUGE_M**2) * _WC**2 * W**2 / ((W**2 + _WR**2) * (W**2 + _WC**2) * (W**2 + _WS**2))
    rng = np.random.default_rng(seed)
    phases = rng.uniform(0.0, 2 * np.pi, (2, W.size))
    k = W * 1e-3  # rad/mm
    # cos(k x + p) = cos(k x) cos p - sin(k x) sin p: the seed-free matrices once per track, then products
    C, Sn = _harmonics(x.size)
    for q, (S, unit) in enumerate(((Sa, 1e3), (Sc, 1.0))):
        amp = unit * scale * np.sqrt(2.0 * S * dW)
        cp, sp = amp * np.cos(phases[q]), amp * np.sin(phases[q])
        out[q, 0] = C @ cp - Sn @ sp
        out[q, 1] = -(Sn @ (cp * k) + C @ (sp * k))
        out[q, 2] = -(C @ (cp * k * k) - Sn @ (sp * k * k))
    return x, out


@lru_cache(maxsize=1)
def _harmonics(n: int) -> tuple[np.ndarray, np.ndarray]:
    """``cos(k x)`` and ``sin(k x)`` of the irregularities' harmonics at the ``n`` samples ``x = 0, _STEP, ..``
    [mm], shape (n, harmonics): shared by every seed over a track of that length (32 MB each for 200 m; one
    length kept)."""
    x = _STEP * np.arange(n)
    k = np.linspace(2 * np.pi / _LAMBDA[1], 2 * np.pi / _LAMBDA[0], _HARMONICS) * 1e-3
    arg = x[:, None] * k
    return np.cos(arg), np.sin(arg)


#: quintic Hermite basis (rows: p0, h p0', h^2 p0'', p1, h p1', h^2 p1'') in powers t^0 .. t^5
_HERMITE5 = np.array(
    [
        [1.0, 0.0, 0.0, -10.0, 15.0, -6.0],
        [0.0, 1.0, 0.0, -6.0, 8.0, -3.0],
        [0.0, 0.0, 0.5, -1.5, 1.5, -0.5],
        [0.0, 0.0, 0.0, 10.0, -15.0, 6.0],
        [0.0, 0.0, 0.0, -4.0, 7.0, -3.0],
        [0.0, 0.0, 0.0, 0.5, -1.0, 0.5],
    ]
)


def _quintic_coefficients(h: float, v: np.ndarray) -> np.ndarray:
    """Per-interval polynomial coefficients in ``t = (x - x_i) / h`` of the C2 quintic Hermite interpolant.

    ``v`` (shape (q, 3, n)) holds values, first and second derivatives at the samples; returns shape
    (n - 1, 6, q) (powers ``t^0 .. t^5``).
    """
    ends = np.concatenate(
        [
            v[:, 0, :-1, None],
            h * v[:, 1, :-1, None],
            h * h * v[:, 2, :-1, None],
            v[:, 0, 1:, None],
            h * v[:, 1, 1:, None],
            h * h * v[:, 2, 1:, None],
        ],
        axis=2,
    )
    return np.einsum("qnk,kp->npq", ends, _HERMITE5)


@dataclass(frozen=True)
class TrackState:
    """Track quantities at some positions (arrays of one shape).

    ``heading`` [rad] and ``offset`` [mm] are the design alignment's direction and lateral position relative
    to its tangent at the first node (the single and double integral of ``kappa``; small angles), from which
    :func:`chord` takes the track between two positions.
    """

    kappa: np.ndarray
    dkappa: np.ndarray
    theta: np.ndarray
    alignment: np.ndarray
    dalignment: np.ndarray
    cross_level: np.ndarray
    dcross_level: np.ndarray
    heading: np.ndarray
    offset: np.ndarray


@dataclass(frozen=True)
class Chord:
    """Where the design track lies seen from the track frame at ``x``, a distance ``ell`` further on.

    ``heading`` is the track direction at ``x + ell`` relative to that at ``x`` [rad] (the integral of the
    curvature over the chord); ``offset`` the lateral position of the track centre line at ``x + ell``
    from the tangent at ``x`` [mm] (the double integral: ``kappa ell^2 / 2`` on a circle); both with their
    rates at speed ``V`` [rad/s, mm/s].  A suspension joining bodies at two track positions is deflected
    by this offset and yawed by this heading when both bodies follow the track; on a curvature step the
    exact integrals differ from ``kappa ell^2 / 2`` with the curvature at one end by up to
    ``ell^2 / (2 R)`` (130 mm for a 19 m bogie spacing entering a 350 m curve).
    """

    heading: np.ndarray
    offset: np.ndarray
    dheading: np.ndarray
    doffset: np.ndarray


@dataclass(frozen=True)
class TrackLayout:
    """Design alignment (piecewise-linear curvature and cant) plus irregularities, along ``0..length``.

    Parameters
    ----------
    length : float
        Track length [mm].
    x_nodes : ndarray
        Positions of the design nodes [mm], increasing, from 0 to ``length``.
    kappa_nodes, theta_nodes : ndarray
        Curvature [1/mm] and cant angle [rad] at the nodes (linear in between: clothoid transitions).
    irregularity_x, irregularity : ndarray
        Irregularity tables (see :func:`irregularities`).
    description : str
        What the layout is, for reports.
    """

    length: float
    x_nodes: np.ndarray
    kappa_nodes: np.ndarray
    theta_nodes: np.ndarray
    irregularity_x: np.ndarray
    irregularity: np.ndarray
    description: str = ""
    _d: dict = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        dx = np.diff(self.x_nodes)
        if np.any(dx <= 0):
            raise RpoError("track layout: node positions must increase")
        slopes = np.diff(self.kappa_nodes) / dx
        # the heading h = int kappa and the offset Y = int h at the nodes (curvature linear in between,
        # constant beyond the ends), for the exact chords of the suspensions
        k0, s0 = self.kappa_nodes[:-1], slopes
        h_nodes = np.concatenate([[0.0], np.cumsum(k0 * dx + 0.5 * s0 * dx**2)])
        y_nodes = np.concatenate([[0.0], np.cumsum(h_nodes[:-1] * dx + 0.5 * k0 * dx**2 + s0 * dx**3 / 6.0)])
        xi = self.irregularity_x
        h = float(xi[1] - xi[0])
        object.__setattr__(
            self,
            "_d",
            {
                "dk": np.concatenate([slopes, [0.0]]),
                "h": h_nodes,
                "Y": y_nodes,
                "step": h,
                "x0": float(xi[0]),
                "poly": _quintic_coefficients(h, self.irregularity),
            },
        )

    def at(self, x: np.ndarray) -> TrackState:
        """Track quantities at positions ``x`` [mm] (any shape)."""
        return _state(self, self._d["poly"][None], np.asarray(x, dtype=float), 0)

    def chord(self, x: np.ndarray, ell: np.ndarray, speed: float) -> Chord:
        """The design track at ``x + ell`` seen from the track frame at ``x`` [mm] (:func:`chord`), at ``speed``
        [mm/s]."""
        x = np.asarray(x, dtype=float)
        ell = np.broadcast_to(np.asarray(ell, dtype=float), x.shape)
        return chord(self.at(x), self.at(x + ell), ell, speed)

    @classmethod
    def tangent(
        cls, length: float, level: IrregularityLevel = "none", seed: int = 0, scale: float = 1.0
    ) -> TrackLayout:
        """Straight track of ``length`` [mm] with optional irregularities."""
        xi, irr = irregularities(length, level, seed, scale)
        z = np.zeros(2)
        return cls(
            length,
            np.array([0.0, length]),
            z,
            z,
            xi,
            irr,
            f"tangent {length / 1e3:g} m, irregularities {level}" + (f" (seed {seed})" if level != "none" else ""),
        )


def _state(design: TrackLayout, poly: np.ndarray, x: np.ndarray, member: np.ndarray | int) -> TrackState:
    """Track quantities of ``design``'s alignment at ``x`` [mm] with the irregularities of ``poly[member]``.

    ``poly`` (layouts, intervals, 6, 2): the quintic coefficients of one or more irregularity realisations on
    ``design``'s sampling; ``member`` (broadcast with ``x``) picks the realisation of each position.
    """
    xn, d = design.x_nodes, design._d
    seg = np.clip(np.searchsorted(xn, x, side="right") - 1, 0, xn.size - 1)
    u = np.clip((x - d["x0"]) / d["step"], 0.0, poly.shape[1] - 1e-9)
    i = u.astype(np.intp)
    t = (u - i)[..., None]
    c = poly[member, i]  # x.shape + (6, q)
    c0, c1, c2, c3, c4, c5 = (c[..., p, :] for p in range(6))
    val = ((((c5 * t + c4) * t + c3) * t + c2) * t + c1) * t + c0
    der = ((((5 * c5 * t + 4 * c4) * t + 3 * c3) * t + 2 * c2) * t + c1) / d["step"]
    # the curvature is linear within a segment and constant beyond the ends
    s = x - xn[seg]
    slope = d["dk"][seg] * (x >= xn[0])
    k, h = design.kappa_nodes[seg], d["h"][seg]
    return TrackState(
        kappa=k + slope * s,
        dkappa=slope * (x < xn[-1]),
        theta=np.interp(x, xn, design.theta_nodes),
        alignment=val[..., 0],
        dalignment=der[..., 0],
        cross_level=val[..., 1],
        dcross_level=der[..., 1],
        heading=h + k * s + 0.5 * slope * s**2,
        offset=d["Y"][seg] + h * s + 0.5 * k * s**2 + slope * s**3 / 6.0,
    )


@dataclass(frozen=True)
class LayoutStack:
    """Layouts of one design alignment with different irregularities, evaluated together (batched passages).

    Parameters
    ----------
    layouts : sequence of TrackLayout
        Same length, design nodes and irregularity sampling; only the irregularities differ (the seeds).
    """

    layouts: tuple[TrackLayout, ...]
    _poly: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        first = self.layouts[0]
        for lay in self.layouts[1:]:
            same = lay.length == first.length and all(
                np.array_equal(getattr(lay, a), getattr(first, a))
                for a in ("x_nodes", "kappa_nodes", "theta_nodes", "irregularity_x")
            )
            if not same:
                raise RpoError("track layouts stacked together must share the design alignment and sampling")
        object.__setattr__(self, "_poly", np.stack([lay._d["poly"] for lay in self.layouts]))

    @property
    def length(self) -> float:
        """Track length [mm]."""
        return self.layouts[0].length

    def at(self, x: np.ndarray) -> TrackState:
        """Track quantities at ``x`` [mm], shape (..., layouts): the last axis is the layout."""
        x = np.asarray(x, dtype=float)
        return _state(self.layouts[0], self._poly, x, np.arange(len(self.layouts)))


def chord(near: TrackState, far: TrackState, ell: np.ndarray, speed: float) -> Chord:
    """The track at ``far``, a distance ``ell`` [mm] on from ``near``, seen from the track frame at ``near``
    (:class:`Chord`), at ``speed`` [mm/s]; small angles (a vehicle's length turns the track by far less
    than a radian)."""
    heading = far.heading - near.heading
    return Chord(
        heading=heading,
        offset=far.offset - near.offset - ell * near.heading,
        dheading=speed * (far.kappa - near.kappa),
        doffset=speed * (heading - ell * near.kappa),
    )


def curve_layout(
    radius: float,
    cant: float,
    gauge: float,
    lead: float,
    transition: float,
    arc: float,
    trail: float,
    level: IrregularityLevel = "none",
    seed: int = 0,
    left: bool = True,
    scale: float = 1.0,
) -> TrackLayout:
    """Tangent - clothoid transition - circular curve - transition - tangent.

    Parameters
    ----------
    radius : float
        Curve radius [mm].
    cant : float
        Cant (superelevation of the outer rail) [mm]; the angle is ``asin(cant / gauge)``.
    gauge : float
        Distance between the rail contact lines used for the cant angle [mm] (e.g. 1500).
    lead, transition, arc, trail : float
        Lengths of the entry tangent, each transition, the circular arc and the exit tangent [mm].
    left : bool
        Curve to the left (``kappa > 0``).
    """
    if radius <= 0 or transition < 0 or arc < 0 or lead < 0 or trail < 0:
        raise RpoError("curve: radius must be > 0 and all lengths >= 0 mm")
    sgn = 1.0 if left else -1.0
    k, th = sgn / radius, sgn * float(np.arcsin(cant / gauge))
    xs = np.cumsum([0.0, lead, transition, arc, transition, trail])
    keep = np.concatenate([[True], np.diff(xs) > 0])
    kap = np.array([0.0, 0.0, k, k, 0.0, 0.0])[keep]
    the = np.array([0.0, 0.0, th, th, 0.0, 0.0])[keep]
    xs = xs[keep]
    xi, irr = irregularities(float(xs[-1]), level, seed, scale)
    return TrackLayout(
        float(xs[-1]),
        xs,
        kap,
        the,
        xi,
        irr,
        f"curve R {radius / 1e3:g} m, cant {cant:g} mm, transitions {transition / 1e3:g} m, irregularities {level}",
    )
