"""Decision variables of the design NLP: which entries of the DAE parameter vector ``p`` are free.

The inverse-design DAE (:mod:`rpo.design.dae`) carries every target and band
parameter in its parameter vector ``p`` (names in ``DesignDAE.layout``).  The
NLP moves a subset of them, plus the centre roll ``φ(0)`` and the wheelset
height ``z_w(0)`` (the vertical offset of the whole design), and nothing else:

* ``ParametricRRD``: ``conicity``, ``onset``, ``delta_r_end``,
  ``delta_r_end_negative`` (``y_end`` is structure: the end of the design range);
* ``SplineRRD`` (the B-spline form, ``optimize.form: bspline``): the values
  ``s_k`` of ΔR* at the spline's uniform grid points. The DAE's parameters are
  the spline's B-spline coefficients ``c = A s`` (``A``: the linear map of the
  not-a-knot interpolation, :attr:`DesignVariables.spline_map`), so the optimum
  is exactly a :class:`SplineRRD` of the pipeline; the NLP requires
  ``c_{k+1} - c_k >= 0`` (a B-spline with non-decreasing coefficients is
  non-decreasing: ΔR* monotone), see :mod:`rpo.optimize.nlp`;
* the band (``ShareBand``: ``centre``, ``share_centre``, ``share_end``; ``FollowBand``:
  ``centre``, ``rate``, ``travel``), every parameter but ``y_end``;
* ``roll0`` (when free) and ``z_w0``.

Every variable has a scale (the NLP works on ``v / scale``, all of order 1).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from rpo.design.dae import DesignDAE
from rpo.design.targets import BandTarget, ParametricBand, ParametricRRD, RRDTarget, SplineBand, SplineRRD
from rpo.errors import SolveError
from rpo.profiles.profile import Profile

__all__ = [
    "Variable",
    "DesignVariables",
    "design_variables",
    "spline_coefficient_map",
    "bspline_start",
    "BAND_DEFAULTS",
    "SPLINE_VALUE_RANGE",
    "TREAD_ANGLE",
    "tread_centre_range",
]

#: default range of each B-spline ΔR* value about its start (``optimize.bounds: {value: [lo, hi]}``) [mm]
SPLINE_VALUE_RANGE = 3.0

#: largest wheel contact angle of the tread where the band's centre contact may lie: the steepest standard tread
#: inclination, 1:20 (EN 13715 treads are 1:40 to 1:20 near the taping line) [rad]
TREAD_ANGLE = 0.05

#: default bounds and scales of band parameters (``centre``: relative to its start value when no tread range is
#: given, see :func:`tread_centre_range`) [mm or -]
BAND_DEFAULTS = {
    "centre": ((-4.0, 4.0), 1.0),
    "share_centre": ((0.5, 0.95), 0.1),
    "share_end": ((0.5, 0.95), 0.1),
    "rate": ((0.02, 1.0), 0.1),
    "travel": ((0.5, 30.0), 1.0),
    "drop_max": ((0.05, 5.0), 0.1),
}


@dataclass(frozen=True)
class Variable:
    """One decision variable.

    Attributes
    ----------
    name : str
        ``rrd.<name>``, ``band.<name>``, ``roll0`` or ``z_w0``.
    start, lower, upper : float
        Start value and bounds, in the variable's own unit (mm, rad or -).
    scale : float
        The NLP variable is ``value / scale``.
    """

    name: str
    start: float
    lower: float
    upper: float
    scale: float


@dataclass(frozen=True)
class DesignVariables:
    """The free parameters and how they enter the DAE parameter vector.

    Attributes
    ----------
    variables : tuple of Variable
    rrd, band : the target structures (their values are the start values)
    p_start : ndarray
        DAE parameter vector of the branch ``y_w >= 0`` at the start (numbers of the
        fixed entries; the free ones are overwritten by :meth:`parameters`).
    spline_map : ndarray or None
        For the B-spline form: ``A`` with ``coefficients = A @ values`` (the ``rrd`` variables are the values
        of ΔR* at the spline grid); ``None`` for the parametric form.
    """

    variables: tuple[Variable, ...]
    rrd: RRDTarget
    band: BandTarget
    p_start: np.ndarray
    spline_map: np.ndarray | None

    @property
    def names(self) -> tuple[str, ...]:
        """Variable names."""
        return tuple(v.name for v in self.variables)

    @property
    def size(self) -> int:
        """Number of variables."""
        return len(self.variables)

    def index(self, name: str) -> int:
        """Position of ``name``."""
        return self.names.index(name)

    @property
    def scale(self) -> np.ndarray:
        """Scales [unit of each variable]."""
        return np.array([v.scale for v in self.variables])

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Scaled lower and upper bounds."""
        s = self.scale
        return np.array([v.lower for v in self.variables]) / s, np.array([v.upper for v in self.variables]) / s

    def start(self) -> np.ndarray:
        """Scaled start vector."""
        return np.array([v.start for v in self.variables]) / self.scale

    def values(self, w) -> dict[str, object]:
        """Unscaled values by name (numpy or CasADi)."""
        return {v.name: w[i] * v.scale for i, v in enumerate(self.variables)}

    def rrd_params(self, w):
        """The ΔR* parameter vector (``rrd`` group of ``p``) from the scaled variables (numpy or CasADi)."""
        vals = self.values(w)
        base = self.rrd.values()
        if self.spline_map is not None:
            samples = [vals[f"rrd.value[{k}]"] for k in range(self.spline_map.shape[1])]
            if isinstance(w, ca.MX | ca.SX):
                return ca.mtimes(ca.DM(self.spline_map), ca.vertcat(*samples))
            return self.spline_map @ np.array(samples, dtype=float)
        names = self.rrd.names
        parts = [vals.get(f"rrd.{n}", base[i]) for i, n in enumerate(names)]
        return ca.vertcat(*parts) if isinstance(w, ca.MX | ca.SX) else np.array(parts, dtype=float)

    def band_params(self, w):
        """The band parameter vector from the scaled variables (numpy or CasADi)."""
        vals = self.values(w)
        base = self.band.values()
        parts = [vals.get(f"band.{n}", base[i]) for i, n in enumerate(self.band.names)]
        return ca.vertcat(*parts) if isinstance(w, ca.MX | ca.SX) else np.array(parts, dtype=float)

    def roll0(self, w, fixed: float):
        """Centre roll [rad]."""
        return self.values(w)["roll0"] if "roll0" in self.names else fixed

    def targets(self, w: np.ndarray) -> tuple[RRDTarget, BandTarget]:
        """Target objects at the (numeric, scaled) variables ``w``, for the numpy pipeline."""
        rp = np.asarray(self.rrd_params(np.asarray(w, dtype=float)), dtype=float).ravel()
        bp = np.asarray(self.band_params(np.asarray(w, dtype=float)), dtype=float).ravel()
        if isinstance(self.rrd, ParametricRRD):
            rrd = ParametricRRD(
                conicity=float(rp[0]),
                onset=float(rp[1]),
                delta_r_end=float(rp[2]),
                delta_r_end_negative=float(rp[3]),
                y_end=float(rp[4]),
            )
        else:
            vals = self.values(np.asarray(w, dtype=float))
            rrd = SplineRRD(self.rrd.y_w, np.array([vals[f"rrd.value[{k}]"] for k in range(self.rrd.y_w.size)]))
        band = replace(
            self.band, **{n: float(bp[i]) for i, n in enumerate(self.band.names) if f"band.{n}" in self.names}
        )
        return rrd, band


def design_variables(
    dae: DesignDAE,
    rrd: RRDTarget,
    band: BandTarget,
    p_start: np.ndarray,
    z_w0: float,
    roll0: float,
    free_roll: bool,
    bounds: dict[str, tuple[float, float]],
    centre_range: tuple[float, float] | None = None,
) -> DesignVariables:
    """The decision variables of a design, with their start values and bounds.

    Parameters
    ----------
    dae : DesignDAE
        Mode ``"both"``.
    rrd, band : start targets
        ``ParametricRRD`` or ``SplineRRD``; ``ShareBand``.
    p_start : ndarray
        Parameter vector of the start design (branch ``y_w >= 0``).
    z_w0, roll0 : float
        Start wheelset height [mm] and centre roll [rad].
    free_roll : bool
        Whether the centre roll is a variable.
    bounds : dict
        ``name -> (lower, upper)`` overriding the defaults (names as in
        ``optimize.bounds`` of the problem: ``conicity``, ``onset``, ``delta_r_end``,
        ``centre``, ``share_centre``, ``share_end``, ``roll0``, ``z_w0`` (relative to
        the start, [mm])).
    centre_range : (float, float), optional
        Default bounds of ``band.centre`` [mm, rail frame] (:func:`tread_centre_range`, widened to hold the
        start); without it, start ± 4 mm.

    Raises
    ------
    SolveError
        ``stage="NLP setup"`` for a band kind the optimiser does not handle or a
        start value outside its bounds.
    """
    if isinstance(band, ParametricBand | SplineBand):
        raise SolveError(
            "NLP setup",
            f"the optimiser moves share and follow bands (target.band.kind: share | follow); got {type(band).__name__}",
        )
    vs: list[Variable] = []

    def add(name: str, start: float, default: tuple[float, float], scale: float) -> None:
        lo, hi = bounds.get(name.split(".", 1)[-1], default)
        if not lo <= start <= hi:
            raise SolveError(
                "NLP setup", f"start value {name} = {start:.6g} is outside optimize.bounds [{lo:.6g}, {hi:.6g}]"
            )
        vs.append(Variable(name, float(start), float(lo), float(hi), scale))

    spline_map = None
    if isinstance(rrd, ParametricRRD):
        add("rrd.conicity", rrd.conicity, (0.02, 0.3), 0.05)
        add("rrd.onset", rrd.onset, (0.5, 0.9 * rrd.y_end), 1.0)
        add("rrd.delta_r_end", rrd.delta_r_end, (2 * 0.02 * rrd.y_end, 4.0 * rrd.delta_r_end), 1.0)
        add("rrd.delta_r_end_negative", rrd.neg, (2 * 0.02 * rrd.y_end, 4.0 * rrd.neg), 1.0)
    else:
        spline_map = spline_coefficient_map(rrd)
        lo, hi = bounds.get("value", (-SPLINE_VALUE_RANGE, SPLINE_VALUE_RANGE))
        for k, (y, v) in enumerate(zip(rrd.y_w, rrd.delta_r, strict=True)):
            # each value may move by the bounds (relative to its start, [mm]), and keeps the sign of y_w
            lower = max(v + lo, 0.0) if y > 0 else v + lo
            upper = min(v + hi, 0.0) if y < 0 else v + hi
            vs.append(Variable(f"rrd.value[{k}]", float(v), float(lower), float(upper), 1.0))
    bvals = band.values()
    for i, name in enumerate(band.names):
        if name == "y_end":
            continue
        v = float(bvals[i])
        default, scale = BAND_DEFAULTS.get(name, ((0.5 * v, 2.0 * v), max(abs(v), 0.1)))
        if name == "centre":
            default = (v + default[0], v + default[1]) if centre_range is None else centre_range
            default = (min(default[0], v), max(default[1], v))
        add(f"band.{name}", v, default, scale)
    if free_roll:
        add("roll0", roll0, (-0.003, 0.003), 1e-3)
    # fixed by default: the NLP measures removal after the least-removal translation (rpo.optimize.nlp)
    lo, hi = bounds.get("z_w0", (0.0, 0.0))
    vs.append(Variable("z_w0", float(z_w0), float(z_w0 + lo), float(z_w0 + hi), 1.0))
    return DesignVariables(tuple(vs), rrd, band, np.asarray(p_start, dtype=float), spline_map)


def tread_centre_range(
    wheel: Profile, rail: Profile, offset: float, cant: float, angle: float = TREAD_ANGLE
) -> tuple[float, float]:
    """Where the band's centre contact may lie on the rail: under the wheel's tread, on the rail's head.

    At ``y_w = 0`` a rail point ``u`` touches the wheel point ``u - offset`` (wheel frame). The range is the
    stretch of ``u`` around the taping line (wheel ``y = 0``) where the wheel's contact angle is at most
    ``angle`` (its tread, not the throat or flange) and the stock rail's slope in its own frame at most
    ``angle + |cant|`` (its head, not the gauge or field face) — the physical default bounds of
    ``band.centre`` (the screening of :mod:`rpo.optimize.nlp` samples them).

    Parameters
    ----------
    wheel, rail : Profile
        The left wheel (wheel frame) and the left stock rail (rail frame).
    offset : float
        ``u - y_wheel`` of the centre contact at zero roll [mm].
    cant : float
        Rail cant [rad].
    angle : float
        Largest tread contact angle [rad].

    Raises
    ------
    SolveError
        ``stage="NLP setup"`` when the taping line is not over the rail's head.
    """
    u = np.arange(rail.y_min, rail.y_max, 0.05)
    with np.errstate(invalid="ignore"):
        ok = (np.abs(np.arctan(wheel.slope(u - offset))) <= angle) & (
            np.abs(np.arctan(rail.slope(u))) <= angle + abs(cant)
        )
    k = int(np.argmin(np.abs(u - offset)))
    if not ok[k]:
        raise SolveError(
            "NLP setup",
            f"the wheel's taping line (rail y = {offset:.2f} mm at the centre) is not over the rail head: "
            "give optimize.bounds.centre",
        )
    lo, hi = k, k
    while lo > 0 and ok[lo - 1]:
        lo -= 1
    while hi < u.size - 1 and ok[hi + 1]:
        hi += 1
    return float(u[lo]), float(u[hi])


def spline_coefficient_map(rrd: SplineRRD) -> np.ndarray:
    """``A`` with ``SplineRRD(y_w, s).values() == A @ s`` (the not-a-knot fit is linear in the samples)."""
    n = rrd.y_w.size
    return np.column_stack([SplineRRD(rrd.y_w, np.eye(n)[j]).values() for j in range(n)])


def bspline_start(rrd: RRDTarget, reach: float, per_side: int) -> SplineRRD:
    """The B-spline form of a start ΔR*: ``2 per_side - 1`` values on a uniform grid over ``[-reach, reach]``.

    The not-a-knot cubic through them has ``2 per_side + 1`` coefficients (``per_side`` on each side of the
    centre). If those of the start are not non-decreasing (an interpolant of a monotone ΔR* may overshoot
    slightly), the NLP's monotonicity rows start violated and Ipopt restores them.
    """
    if isinstance(rrd, SplineRRD) and rrd.y_w.size == 2 * per_side - 1:
        return rrd
    y = np.linspace(-reach, reach, 2 * per_side - 1)
    return SplineRRD(y, rrd.evaluate(y))
