"""Conformal patches seen by the design NLP: a loaded patch width from the wheel poses' gaps to the rail.

The verification (:func:`rpo.contact.loaded.loaded_contact_sweep`) calls a Kik-Piotrowski (KP) patch
*conformal* when it is wider than ``CONFORMAL_FACTOR = 1.25`` times the Hertz width ``w_ref(N)`` of the
reference non-conformal contact (a cylindrical tread of the wheel's nominal radius ``r0`` on an R300 crown)
at the same normal force ``N``.

Threshold contact
    The KP contact of a parabolic gap ``f(y) = κ y² / 2`` (longitudinal curvature ``1 / r0``) is exactly as
    wide as the criterion, ``W_t = 1.25 w_ref(N)``, for one curvature ``κ_t`` (:func:`threshold_contact`,
    bisection on the KP width): 2.27e-3 /mm for r0 = 430 mm (2.266e-3 at 10 kN, 2.273e-3 at 83.4 kN) — a
    contact of relative radius 440 mm against the reference's 300 mm. KP's patch is where the gap is below its
    virtual penetration ``δ0``; at the threshold ``δ0_t = κ_t (W_t/2)² / 2`` and the "load"
    ``S_t = ∫ (δ0_t - f)_+ dy = (4/3) δ0_t W_t / 2``. KP is self-similar in the force (lengths ∝ N^(1/3),
    gaps ∝ N^(2/3)), so ``κ_t`` does not depend on the load (up to the strip grid: 0.3 % between the loads).
Patch width of a designed contact
    KP's normal force is ``N = (π c / k_x) ∫ (δ0 - f(y))_+ dy`` (semi-elliptic strips of half-length
    ``sqrt(2 (δ0 - f) / k_x)``, pressure scale ``c``). Taking the threshold contact's ``c`` and ``k_x``, the
    patch of a gap ``f`` carries the same force when ``∫ (δ0 - f)_+ dy = S_t``: that equation gives its
    ``δ0`` and the patch width is the measure of ``{y: f(y) < δ0}``. For a parabolic gap this is exact at the
    threshold (width ``W_t`` at ``κ_t``) and on the same side of ``W_t`` as KP for any parabola; on the designed
    rails it over-estimates the KP width by a few % and is at most 0.034 below it (as a fraction of the
    reference width, measured against the verification's KP patches, docs/optimization.md §3).
The gap over the patch
    The NLP has the rail where it is traced (every other grid point of the traced range) and, beyond the
    traced ends, models the splice's rail (:func:`rpo.design.splice.splice_rail`): its rope starts at the band
    end along the band's tangent and stays under the wheel of the last pose it keeps clear (``y_end +
    RESERVE``) lowered by the clearance ramp (:func:`splice_drop`), and under the stock. The gap of pose ``k``
    to each sample is its vertical gap in the wheelset frame, clipped at 0 (the rail is never above the pose's
    own wheel), times ``cos γ_k`` (normal to the contact), over rail lengths ``Δu / cos γ_k``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np
from scipy.optimize import brentq

from rpo.contact.kik_piotrowski import kik_piotrowski
from rpo.contact.loaded import CONFORMAL_FACTOR, hertz_reference_width, strip_grid
from rpo.contact.materials import contact_modulus
from rpo.design.splice import TRANSITIONS

__all__ = [
    "ThresholdContact",
    "threshold_contact",
    "patch_width_function",
    "splice_drop",
    "NEWTON_STEPS",
    "EXTENT_FACTOR",
]

#: Newton steps on ``∫ (δ - f)_+ = S_t`` from ``δ0_t`` (the integral is convex in δ: from the right of the root
#: Newton decreases monotonically; measured: 6 steps converge to < 1e-6 of δ on the designs of §3)
NEWTON_STEPS = 6
#: the rail is sampled beyond the traced ends over this many threshold half-widths [-]
EXTENT_FACTOR = 1.6
#: smoothing of max(., 0) in the patch integral, as a fraction of the threshold's virtual penetration [-]:
#: the width's indicator then changes over ~0.3 mm of rail at the patch edge, the spacing of the traced points
SMOOTHING = 0.1
#: lateral strips of the KP threshold solve [mm] (the width is exact to a strip)
THRESHOLD_STRIP = 0.01


@dataclass(frozen=True)
class ThresholdContact:
    """The KP contact of a parabolic gap that is just conformal, at one normal force.

    Attributes
    ----------
    normal_force : float
        N [N].
    kappa : float
        Lateral relative curvature ``κ_t`` of the parabolic gap [1/mm].
    width : float
        Its KP patch width ``W_t = CONFORMAL_FACTOR × w_ref(N)`` [mm].
    virtual_penetration : float
        ``δ0_t = κ_t (W_t/2)² / 2`` [mm].
    area : float
        ``S_t = ∫ (δ0_t - f)_+ dy = (4/3) δ0_t W_t / 2`` [mm²].
    """

    normal_force: float
    kappa: float
    width: float
    virtual_penetration: float
    area: float

    def scaled(self, force: ca.MX | float) -> tuple:
        """``(W_t, δ0_t, S_t)`` at another normal force (KP is self-similar: N^(1/3), N^(2/3), N)."""
        s = (force / self.normal_force) ** (1.0 / 3.0)
        return self.width * s, self.virtual_penetration * s * s, self.area * s**3


@lru_cache(maxsize=16)
def threshold_contact(normal_force: float, radius: float) -> ThresholdContact:
    """The threshold contact at ``normal_force`` [N] for a wheel of nominal radius ``radius`` [mm].

    ``κ_t`` by bisection on the KP width of ``f = κ y² / 2`` (longitudinal curvature ``1 / radius``, steel)
    against ``CONFORMAL_FACTOR × hertz_reference_width(N, radius)``, the verification's criterion.
    """
    E = contact_modulus()
    y = strip_grid(THRESHOLD_STRIP)
    target = CONFORMAL_FACTOR * float(hertz_reference_width(normal_force, radius))

    def width(kappa: float) -> float:
        kp = kik_piotrowski(
            y, (0.5 * kappa * y * y)[None], np.full((1, y.size), 1.0 / radius), np.array([normal_force]), E
        )
        return float(kp.width[0])

    kappa = brentq(lambda k: width(k) - target, 1e-4, 2e-2, xtol=1e-8)
    d0 = 0.5 * kappa * (0.5 * target) ** 2
    return ThresholdContact(float(normal_force), float(kappa), target, d0, 4.0 / 3.0 * d0 * 0.5 * target)


def patch_width_function(n_samples: int) -> ca.Function:
    """SX Function ``(gap[1×n], length[1×n], δ0_t, S_t) -> width`` of one wheel pose [mm].

    ``gap`` is the normal gap of the pose to each rail sample (≥ 0) [mm], ``length`` the rail length each
    sample stands for [mm]. Solves ``A(δ) = Σ length (δ - gap)_+ = S_t`` by Newton from ``δ0_t``
    (:data:`NEWTON_STEPS`) and returns ``A'(δ) = Σ length [gap < δ]`` (smoothed by :data:`SMOOTHING` δ0_t).
    """
    g = ca.SX.sym("gap", 1, n_samples)
    w = ca.SX.sym("length", 1, n_samples)
    d0, S = ca.SX.sym("delta0"), ca.SX.sym("S")
    eps = SMOOTHING * d0

    def area_width(delta):
        x = delta - g
        r = ca.sqrt(x * x + eps * eps)
        return ca.sum2(w * 0.5 * (x + r)), ca.sum2(w * 0.5 * (1.0 + x / r))

    delta = d0
    for _ in range(NEWTON_STEPS):
        a, da = area_width(delta)
        delta = delta - (a - S) / ca.fmax(da, 1e-3 * S / d0)
    return ca.Function("patch_width", [g, w, d0, S], [area_width(delta)[1]], ["gap", "length", "delta0", "S"], ["W"])


def splice_drop(d: ca.MX, kappa_end: ca.MX, clear: float) -> ca.MX:
    """How far the splice's rail lies under the extreme wheel at ``d`` mm beyond the band end [mm].

    :func:`rpo.design.splice.splice_rail` puts the rail beyond the band under the ceiling ``envelope - clear ·
    S3(d / L)`` (cubic smoothstep) as the highest concave curve from the band end: on a straight or convex
    envelope that curve follows the ramp to its inflection (``d = L/2``) and goes on along its tangent, so it
    drops by ``clear (3t² - 2t³)`` (``t = d/L ≤ 1/2``), then ``clear (1/2 + 1.5 (t - 1/2))``. ``L`` is at most
    ``sqrt(6 clear / κ_end)`` (the band end's relative curvature, ``_longest_ramps``) and at most the longest
    of :data:`TRANSITIONS`; the longest ramp drops least: the highest rail the splice may leave (conservative).
    """
    L = ca.fmin(ca.sqrt(6.0 * clear / ca.fmax(kappa_end, 1e-6)), TRANSITIONS[-1])
    t = ca.fmax(d, 0.0) / L
    return clear * ca.if_else(t <= 0.5, t * t * (3.0 - 2.0 * t), 0.5 + 1.5 * (t - 0.5))
