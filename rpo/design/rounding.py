"""Rounding of a rail head's convex corners: the morphological opening of the head by a disk.

The head is the region under a curve ``z(y)`` (rail frame). Its *opening* by a
disk of radius ``R`` is the union of all such disks that fit inside it: at each
``y`` the new height is the highest point of a disk that lies under the curve
everywhere. The opening

* is anti-extensive: the result never lies above the curve (metal is only
  removed, so a removal-only rail stays removal-only and a rail under a wheel
  envelope stays under it);
* is idempotent and leaves every part of the curve where a disk of radius ``R``
  touches from below unchanged — convex arcs of radius ``>= R``, straight
  parts, and every concave part;
* replaces each convex corner, and each convex arc sharper than ``R``, by an arc
  of radius ``R`` tangent to both sides.

So the curvature of the result is at most ``1/R`` wherever it is convex.

Sampled form (:func:`open_head`): the disks are the ones tangent to the curve
at each sample (centre ``R`` along the inward normal, from the sample's slope)
plus disks on a fine uniform grid of centre abscissae, each lowered until it
lies under every sample within ``R`` (the erosion); the result at each sample
is the highest point over the disks that reach it (the dilation). Where the
disk tangent at a sample fits, that sample is returned exactly (not merely
within a discretisation error), so the rounding changes nothing but the corners,
and only the samples whose tangent disk is blocked are computed.
"""

from __future__ import annotations

import numpy as np

__all__ = ["open_head", "CENTRE_STEP"]

#: spacing of the extra disk centres, as a fraction of the sample spacing: the arc that rounds a corner is
#: represented by the best of these centres, within (step / 2)^2 / (2 R) of the exact opening
CENTRE_STEP = 0.25


def _erode(y: np.ndarray, z: np.ndarray, c: np.ndarray, radius: float) -> np.ndarray:
    """Highest centre heights ``w(c)`` of disks of ``radius`` under every sample ``(y, z)`` within ``radius`` [mm]."""
    lo = np.searchsorted(y, c - radius, side="left")
    hi = np.searchsorted(y, c + radius, side="right")
    width = int(np.max(hi - lo)) if c.size else 0
    w = np.full(c.shape, np.inf)
    for start in range(0, c.size, 512):  # chunks bound the (chunk, window) work array
        sl = slice(start, start + 512)
        j = lo[sl, None] + np.arange(width)[None, :]
        inside = j < hi[sl, None]
        jj = np.minimum(j, y.size - 1)
        d = y[jj] - c[sl, None]
        top = z[jj] - np.sqrt(np.maximum(radius * radius - d * d, 0.0))
        w[sl] = np.min(np.where(inside & (np.abs(d) <= radius), top, np.inf), axis=1)
    return w


def _dilate(y: np.ndarray, c: np.ndarray, w: np.ndarray, radius: float) -> np.ndarray:
    """Highest point over the disks of centres ``(c, w)`` at each ``y`` (``-inf`` where none reaches) [mm].

    The mirror image of :func:`_erode`: the highest disk top over ``y`` is minus the lowest centre under the
    negated tops.
    """
    order = np.argsort(c)
    return -_erode(c[order], -w[order], y, radius)


def open_head(y: np.ndarray, z: np.ndarray, slope: np.ndarray, radius: float) -> np.ndarray:
    """Opening of the region under the sampled curve ``z(y)`` by a disk of ``radius``: its convex corners rounded.

    Parameters
    ----------
    y : ndarray
        Increasing lateral positions [mm].
    z : ndarray
        Heights of the curve (rail frame, z up) [mm].
    slope : ndarray
        ``dz/dy`` at ``y`` (e.g. of the curve's spline); sets the disks tangent at each sample.
    radius : float
        Disk radius ``R`` [mm] (``> 0``): no convex part of the result is sharper than ``R``.

    Returns
    -------
    ndarray
        The rounded heights at ``y`` [mm]: ``<= z`` everywhere, ``== z`` where the disk tangent at the sample
        fits under the curve. Near the ends, disks may reach past the samples (the curve is taken as open there).
    """
    y, z, slope = (np.asarray(a, dtype=float) for a in (y, z, slope))
    if not radius > 0.0:
        raise ValueError(f"rounding radius must be > 0 mm, got {radius}")
    if not (np.all(np.isfinite(z)) and np.all(np.isfinite(slope)) and np.all(np.diff(y) > 0.0)):
        raise ValueError("rounding needs finite heights and slopes at increasing positions")
    k = 1.0 / np.sqrt(1.0 + slope * slope)
    tangent = y + radius * slope * k  # centre abscissae of the disks tangent at each sample
    wt = _erode(y, z, tangent, radius)
    d = y - tangent
    # the erosion's own term for the sample itself, in the same floating-point operations: a tangent disk that
    # fits has exactly this height, one held lower by another sample is blocked
    rise = np.sqrt(np.maximum(radius * radius - d * d, 0.0))
    blocked = wt < z - rise
    out = z.copy()
    if not blocked.any():
        return out
    yb = y[blocked]

    def near(x: np.ndarray) -> np.ndarray:  # within radius of a blocked sample: the disks that can reach one
        i = np.clip(np.searchsorted(yb, x), 1, yb.size)
        return np.minimum(np.abs(x - yb[i - 1]), np.abs(x - yb[np.minimum(i, yb.size - 1)])) <= radius

    h = float(np.min(np.diff(y))) * CENTRE_STEP
    fill = np.arange(yb[0] - radius, yb[-1] + radius + h, h)
    fill = fill[near(fill)]
    wf = _erode(y, z, fill, radius)
    peaks = _peaks(y, z, fill, wf, radius)
    keep = near(tangent) & np.isfinite(wt)
    c = np.concatenate([tangent[keep], fill, peaks])
    w = np.concatenate([wt[keep], wf, _erode(y, z, peaks, radius)])
    ok = np.isfinite(w)
    # each blocked sample is reached at least by its own (lowered) tangent disk, whatever the floating-point
    # rounding of |d| <= radius in the dilation
    own = wt[blocked] + rise[blocked]
    out[blocked] = np.minimum(np.maximum(_dilate(yb, c[ok], w[ok], radius), own), z[blocked])
    return out


def _peaks(y: np.ndarray, z: np.ndarray, c: np.ndarray, w: np.ndarray, radius: float) -> np.ndarray:
    """Abscissae of the highest disks near each local maximum of ``w`` on the uniform centres ``c`` [mm].

    In a corner the disk is held by both sides: moving its centre by ``δ`` lowers it by ``δ`` times the
    slope of the side it moves toward, so a grid of centres alone would round the corner too deep by up to
    half a grid step times that slope. Golden-section search on ``[c_{m-1}, c_{m+1}]`` (50 steps: 1e-10 of
    the bracket) finds the disk that touches both sides.
    """
    m = np.nonzero((w[1:-1] >= w[:-2]) & (w[1:-1] >= w[2:]) & np.isfinite(w[1:-1]))[0] + 1
    a, b = c[m - 1], c[m + 1]
    g = 0.5 * (np.sqrt(5.0) - 1.0)
    x1, x2 = b - g * (b - a), a + g * (b - a)
    w1, w2 = _erode(y, z, x1, radius), _erode(y, z, x2, radius)
    for _ in range(50):
        left = w1 >= w2  # the maximum lies in [a, x2]
        a, b = np.where(left, a, x1), np.where(left, x2, b)
        x1, x2 = np.where(left, b - g * (b - a), x2), np.where(left, x1, a + g * (b - a))
        fresh = np.where(left, x1, x2)
        wn = _erode(y, z, fresh, radius)
        w1, w2 = np.where(left, wn, w2), np.where(left, w1, wn)
    return 0.5 * (a + b)
