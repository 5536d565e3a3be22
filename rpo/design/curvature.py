"""Wheel-rail relative curvature of a designed band at the scale of a contact patch.

The DAE gives the relative curvature ``kappa_rel = kappa_wheel - kappa_rail`` at each traced contact point
(``DesignTrace`` columns ``kappa_rel_<side>``, the convention of :mod:`rpo.design.dae`). Pointwise it inherits
what the profile representation does at the wheel's arc junctions: there the true curvature jumps (LMA's
1:40 cone meets its R450 tread at wheel y = -4.25 mm) and the C2 cubic through the profile points overshoots
it, decaying by a factor 2 - sqrt(3) per 0.05 mm knot. On a followed rail whose contact nearly stops
(``kappa_rel ~ kappa_wheel / rate``, docs/loaded_contact.md) that overshoot becomes a spike of ``kappa_rel``
over ~0.1 mm of the wheel — a property of the interpolant, not of the wheel, and far below any patch.

What decides whether the contact is conformal is the gap over the patch. Its secant curvature over ``±a``,
``(g(+a) + g(-a) - 2 g(0)) / a^2``, is the triangle-weighted mean of the gap's curvature over the window, and
the gap is wheel minus rail, so it is computed here from the wheel profile at the wheel contact ``q`` and the
spliced rail at the rail contact ``u``, each in its own frame (both nearly parallel to the common tangent; the
frames differ by cant and roll, ~0.03 rad, a cos^2 change below 1e-3).
"""

from __future__ import annotations

import numpy as np

from rpo.design.pipeline import RailDesign
from rpo.track import Side

__all__ = ["PATCH_HALF_WIDTH", "patch_relative_curvature"]

#: half width of the window [mm]: three times the ringing length of the profile spline at a curvature jump
#: (~0.3 mm) and below the Hertz half-width of a tread contact at the smallest goal load (2.5 mm at 10 kN)
PATCH_HALF_WIDTH = 1.0


def _secant_curvature(height, x: np.ndarray, a: float) -> np.ndarray:
    """``z''/(1 + z'^2)^1.5`` of ``height`` at ``x`` from the secant over ``±a`` [1/mm]."""
    zm, z0, zp = height(x - a), height(x), height(x + a)
    d2 = (zp + zm - 2.0 * z0) / (a * a)
    d1 = (zp - zm) / (2.0 * a)
    return d2 / (1.0 + d1 * d1) ** 1.5


def patch_relative_curvature(design: RailDesign, side: Side, half_width: float = PATCH_HALF_WIDTH) -> np.ndarray:
    """Relative curvature of the gap over ``±half_width`` at every traced pose of ``side`` [1/mm].

    Same convention as the DAE's ``kappa_rel``: ``kappa_wheel - kappa_rail`` with ``kappa_wheel = -w''/(...)``
    in the wheel profile's frame and ``kappa_rail = z''/(...)`` in the rail's; positive is a gap that opens
    away from the contact (non-conformal). The wheel's window is clipped to its profile (the flange tip and
    field end lie far from any band).
    """
    tr = design.trace
    wheel = design.pair.wheel(side)
    rail = design.rails[side].profile
    q = np.clip(tr.data[f"y_wheel_{side}"], wheel.y_min + half_width, wheel.y_max - half_width)
    u = tr.data[f"y_rail_{side}"]
    kappa_wheel = -_secant_curvature(wheel.height, q, half_width)
    kappa_rail = _secant_curvature(rail.height, u, half_width)
    return kappa_wheel - kappa_rail
