"""Hertz theory of elliptical contact, vectorised over many contacts.

Coordinates of a contact (the contact frame): ``x`` along the rolling
direction, ``y`` lateral in the common tangent plane, the normal pointing
from the rail into the wheel.  Near the contact the undeformed gap is
``g(x, y) = A x^2 + B y^2``; ``A`` and ``B`` [1/mm] are the (half) relative
principal curvatures.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import elliprd, elliprf

from rpo.errors import StressError

#: smallest minor/major semi-axis ratio solved for (A/B = 1e-12 or so); beyond it the contact is a line
_K_MIN = 1.0e-7
#: iteration cap of the eccentricity root (Illinois converges in about 10-40 from the whole bracket)
_ILLINOIS_ITERATIONS = 200
#: the first bracket around the classical estimate log k = -(2/3) log(B/A), which overestimates k as B/A grows
#: (by 0.03 in log k at B/A = 10, 1.1 at 5e5): this times (1 + log B/A) below it, a quarter of that above
_BRACKET = 0.1


@dataclass(frozen=True)
class HertzContact:
    """Hertz solution of one or many elliptical contacts (arrays of a common shape).

    Attributes
    ----------
    A, B : ndarray
        Relative curvatures in the rolling and lateral directions [1/mm].
    normal_force : ndarray
        Normal force N [N].
    a, b : ndarray
        Semi-axes of the contact ellipse along ``x`` (rolling) and ``y`` (lateral) [mm].
    p_max : ndarray
        Peak pressure ``p0 = 3 N / (2 pi a b)`` [MPa].
    approach : ndarray
        Normal approach (rigid-body interpenetration) ``delta`` of the two bodies [mm].
    """

    A: np.ndarray
    B: np.ndarray
    normal_force: np.ndarray
    a: np.ndarray
    b: np.ndarray
    p_max: np.ndarray
    approach: np.ndarray

    @property
    def area(self) -> np.ndarray:
        """Contact area ``pi a b`` [mm^2]."""
        return np.pi * self.a * self.b


def wheel_rail_curvatures(
    rolling_radius: np.ndarray, wheel_slope: np.ndarray, wheel_curvature: np.ndarray, rail_curvature: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Relative curvatures ``(A, B)`` of a wheel-rail contact [1/mm].

    Parameters
    ----------
    rolling_radius : array_like
        Rolling radius ``r = r0 + z_wheel`` at the contact [mm].
    wheel_slope : array_like
        Slope ``dz/dy`` of the wheel profile at the contact, in the wheel's own frame [-].
    wheel_curvature, rail_curvature : array_like
        Signed profile curvatures from :meth:`rpo.profiles.profile.Profile.curvature` at the
        contact [1/mm]: positive for the concave wheel throat, negative for the convex rail head.

    Returns
    -------
    A, B : ndarray
        Rolling-direction and lateral relative curvatures [1/mm].

    Notes
    -----
    The wheel is a surface of revolution: by Meusnier's theorem its normal
    curvature along the rolling direction is ``cos(gamma_w) / r``, where
    ``gamma_w = atan(dz/dy)`` is the angle between the surface normal and the
    radius (the wheel profile slope in the wheel frame, which is the contact
    angle measured from the wheelset axis).  The rail is straight
    longitudinally, so ``A = cos(gamma_w) / (2 r)``.

    Laterally, ``Profile.curvature`` is positive where the curve bends
    toward its frame's ``+z``; the material of both bodies lies on the ``-z``
    side of its profile (wheel: toward the axle; rail: below the head).  The
    curvature counted positive for a convex body is therefore ``-kappa`` for
    both, and ``B = -(kappa_wheel + kappa_rail) / 2``.  ``B <= 0`` means the
    wheel throat is at least as hollow as the rail is round: conformal
    contact, outside Hertz theory.
    """
    r = np.asarray(rolling_radius, dtype=float)
    cos_w = 1.0 / np.sqrt(1.0 + np.asarray(wheel_slope, dtype=float) ** 2)
    A = 0.5 * cos_w / r
    B = -0.5 * (np.asarray(wheel_curvature, dtype=float) + np.asarray(rail_curvature, dtype=float))
    return A, B


def hertz_validity(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Reason why Hertz theory does not apply, per contact (``""`` where it does).

    Parameters
    ----------
    A, B : array_like
        Relative curvatures [1/mm].

    Returns
    -------
    ndarray of str
        ``""`` (valid), or a sentence naming the violated assumption.
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    A, B = np.broadcast_arrays(A, B)
    out = np.full(A.shape, "", dtype=object)
    bad = ~(np.isfinite(A) & np.isfinite(B))
    out[bad] = "non-finite relative curvature"
    conformal = ~bad & ((A <= 0.0) | (B <= 0.0))
    out[conformal & (B <= 0.0)] = "non-positive lateral relative curvature B (conformal or concave contact)"
    out[conformal & (A <= 0.0)] = "non-positive longitudinal relative curvature A"
    return out


def ellipse_ratio(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Minor/major semi-axis ratio ``k = b/a <= 1`` of the Hertz ellipse [-].

    Solves the eccentricity equation (``A <= B`` after ordering, ``k`` the
    ratio of the semi-axis along the larger curvature to the other)

    ``B/A = (3 R_F(0, k^2, 1) / R_D(0, k^2, 1) - 1) / k^2``,

    which is Hertz's ``B/A = (E(e)/k^2 - K(e)) / (K(e) - E(e))`` with
    ``e^2 = 1 - k^2`` written with Carlson's symmetric integrals
    (``K = R_F``, ``K - E = e^2 R_D / 3``) so that it has no cancellation
    near the circle.  The right-hand side decreases monotonically from
    ``+inf`` (k -> 0) to 1 (k = 1); the root is bracketed on ``log k`` and found by the Illinois variant of
    regula falsi (superlinear, the bracket kept) to machine precision in ``log k``.
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    shape = np.broadcast_shapes(A.shape, B.shape)
    ratio = np.atleast_1d(np.maximum(A, B) / np.minimum(A, B)).ravel()

    def excess(u: np.ndarray, log_target: np.ndarray) -> np.ndarray:
        # log of the right-hand side against log B/A: nearly linear in log k (the side is ~k^-1.5 for small k),
        # so that regula falsi converges in a few steps
        k2 = np.exp(2.0 * u)
        return np.log((3.0 * elliprf(0.0, k2, 1.0) / elliprd(0.0, k2, 1.0) - 1.0) / k2) - log_target

    # bracket around k = (A/B)^(2/3) (the Hertz ellipse's classical approximation), widened to the whole range
    # [K_MIN, 1] where it does not hold the root
    log_ratio = np.log(ratio)
    guess = -(2.0 / 3.0) * log_ratio
    width = _BRACKET * (1.0 + log_ratio)
    lo = np.maximum(guess - width, np.log(_K_MIN))
    hi = np.minimum(guess + 0.25 * width, 0.0)
    f_lo, f_hi = excess(lo, log_ratio), excess(hi, log_ratio)  # f decreases: f_lo > 0 >= f_hi around the root
    wide = ~((f_lo > 0.0) & (f_hi <= 0.0))
    lo[wide], hi[wide] = np.log(_K_MIN), 0.0
    f_lo[wide], f_hi[wide] = excess(lo[wide], log_ratio[wide]), excess(hi[wide], log_ratio[wide])
    root = np.where(f_hi >= 0.0, hi, np.where(wide, lo, guess))  # a circle (ratio 1) is its own root
    todo = np.flatnonzero((f_hi < 0.0) & (f_lo > 0.0))
    side = np.zeros(todo.size, dtype=np.int8)  # which end was kept last (-1 lo, +1 hi), for the Illinois halving
    for _ in range(_ILLINOIS_ITERATIONS):
        if todo.size == 0:
            break
        a, b, fa, fb = lo[todo], hi[todo], f_lo[todo], f_hi[todo]
        c = b - fb * (b - a) / (fb - fa)
        c = np.where((c > a) & (c < b), c, 0.5 * (a + b))  # rounding at a converged bracket: bisect
        fc = excess(c, log_ratio[todo])
        right = fc > 0.0  # the root is above c: c is the new lower end
        lo[todo] = np.where(right, c, a)
        hi[todo] = np.where(right, b, c)
        f_lo[todo] = np.where(right, fc, np.where(side == -1, 0.5 * fa, fa))
        f_hi[todo] = np.where(right, np.where(side == 1, 0.5 * fb, fb), fc)
        side = np.where(right, 1, -1).astype(np.int8)  # the end kept unchanged: hi when c moved lo
        step = np.abs(c - root[todo])
        root[todo] = c
        # converged when the estimate stops moving (superlinear steps) or the bracket has closed
        tol = 4.0 * np.finfo(float).eps * np.maximum(1.0, np.abs(c))
        done = (fc == 0.0) | (step <= tol) | (hi[todo] - lo[todo] <= tol)
        todo, side = todo[~done], side[~done]
    return np.exp(root).reshape(shape)


def hertz(A: np.ndarray, B: np.ndarray, normal_force: np.ndarray, modulus: float) -> HertzContact:
    """Hertz contact of two elastic bodies with relative curvatures ``A``, ``B`` under force ``N``.

    Parameters
    ----------
    A, B : array_like
        Relative curvatures along ``x`` (rolling) and ``y`` (lateral) [1/mm], both > 0.
    normal_force : array_like
        Normal force N >= 0 [N].
    modulus : float
        Contact modulus ``E*`` [MPa] (:func:`rpo.contact.materials.contact_modulus`).

    Returns
    -------
    HertzContact
        Semi-axes, peak pressure and approach, broadcast to a common shape.

    Raises
    ------
    StressError
        A negative force, or any contact outside Hertz theory (``A <= 0`` or
        ``B <= 0``: conformal / concave contact); the message names the first
        offending contact and the reason.

    Notes
    -----
    With the major semi-axis ``c`` along the direction of the smaller
    relative curvature ``A_min``, the minor one ``k c`` (``k`` from
    :func:`ellipse_ratio`), and Carlson's integrals ``R_F = R_F(0, k^2, 1)``,
    ``R_D = R_D(0, k^2, 1)`` (Johnson 1985, §4.2, eqs. 4.39-4.41 rewritten):

    * ``c^3 = N R_D / (2 pi E* A_min)``,
    * ``p0 = 3 N / (2 pi a b)``,
    * ``delta = 3 N R_F / (2 pi E* c)``.

    For a circle (``A = B = 1/(2R)``): ``a^3 = 3 N R / (4 E*)``,
    ``delta = a^2 / R``.
    """
    A, B, N = np.broadcast_arrays(
        np.asarray(A, dtype=float), np.asarray(B, dtype=float), np.asarray(normal_force, dtype=float)
    )
    if not modulus > 0.0:
        raise StressError(f"Hertz: contact modulus E* = {modulus} MPa must be > 0")
    neg = ~(N >= 0.0)
    if neg.any():
        i = int(np.flatnonzero(neg.ravel())[0])
        raise StressError(f"Hertz: normal force must be >= 0 N, got {N.ravel()[i]} N (contact {i})")
    why = hertz_validity(A, B)
    invalid = why != ""
    if invalid.any():
        i = int(np.flatnonzero(invalid.ravel())[0])
        raise StressError(
            f"Hertz theory does not apply to contact {i} (A = {A.ravel()[i]:.4g} 1/mm, "
            f"B = {B.ravel()[i]:.4g} 1/mm): {why.ravel()[i]}; use the 'kp' or 'bem' model"
        )
    k = ellipse_ratio(A, B)
    k2 = k * k
    rf = elliprf(0.0, k2, 1.0)
    rd = elliprd(0.0, k2, 1.0)
    a_min = np.minimum(A, B)
    c = np.cbrt(N * rd / (2.0 * np.pi * modulus * a_min))
    along_x = A <= B
    a = np.where(along_x, c, k * c)
    b = np.where(along_x, k * c, c)
    with np.errstate(invalid="ignore", divide="ignore"):
        p0 = np.where(N > 0.0, 1.5 * N / (np.pi * a * b), 0.0)
        delta = np.where(N > 0.0, 1.5 * N * rf / (np.pi * modulus * c), 0.0)
    return HertzContact(A=A, B=B, normal_force=N, a=a, b=b, p_max=p0, approach=delta)


def hertz_compliance(A: np.ndarray, B: np.ndarray, modulus: float) -> np.ndarray:
    """Coefficient ``C`` of ``delta = C N^(2/3)`` for a Hertz contact [mm / N^(2/3)].

    The normal force at an approach ``delta`` is then ``N = (delta / C)^(3/2)``.
    """
    return hertz(A, B, 1.0, modulus).approach
