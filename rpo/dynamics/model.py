"""Equations of motion: wheelsets, bogie frames and car body in track-following coordinates.

Every body moves with the speed ``V`` along the track; its coordinates are measured from the design
track frame at its own position: lateral displacement ``y`` [mm], yaw ``psi`` [rad] relative to the
track direction, and (bogie frames, car body) roll ``phi`` [rad], positive when the left side rises.
A wheelset's roll and vertical position follow its lateral position relative to the rails through
the rigid contact constraint of the contact tables (no inertia in them).  The equations, the
suspension geometry and the creepage kinematics are written out in ``docs/dynamics.md``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

import numpy as np

from rpo.contact.materials import GRAVITY
from rpo.dynamics.creep import creep_forces
from rpo.dynamics.lateral_track import LateralTrack
from rpo.dynamics.tables import COMMON_FIELDS, N_PATCHES, PATCH_FIELDS, ContactField, FieldStack
from rpo.dynamics.track import LayoutStack, TrackLayout, TrackState, chord
from rpo.dynamics.vehicle import ModelKind, Vehicle
from rpo.dynamics.vertical import VerticalTrack

__all__ = ["DynamicsModel", "WheelsetForces", "stack_models"]

_TRACK_FIELDS = tuple(f.name for f in fields(TrackState))


def _part(tr: TrackState, which: slice | np.ndarray) -> TrackState:
    """The track quantities of some of the positions (a slice or an index array)."""
    return TrackState(*(getattr(tr, f)[which] for f in _TRACK_FIELDS))


_SIGN = np.array([1.0, -1.0])[:, None, None, None]  # side sign, shape (2 sides, 1 slot, 1 wheelset, 1 batch)
_SIDE = _SIGN[:, 0]  # shape (2 sides, 1 wheelset, 1 batch)
_NQ0 = len(COMMON_FIELDS)  # the wheelset quantities precede the patch quantities in ContactField rows


@dataclass(frozen=True)
class WheelsetForces:
    """Contact results of the wheelsets at one instant (arrays of shape (2 sides, m wheelsets) unless noted).

    ``lateral`` is the force of the wheel on the rail, positive outward (toward the field side) [N];
    ``vertical`` the vertical wheel load Q [N]; ``wear`` the wear number ``T gamma`` summed over the patches
    [N]; ``fy``, ``mz`` (shape (m,)) the total lateral force [N] and yaw moment [N mm] of the contacts on each
    wheelset; ``roll`` (m,) the wheelset roll [rad]; ``delta_r`` (m,) [mm]; ``y_rail`` (2, 2, m) rail contact
    positions of both patches [mm]; ``weight`` (2, 2, m) their shares of the wheel load; ``arm`` (2, m) the
    load-weighted lateral arm of each wheel's contacts from the wheelset centre [mm] (+ toward the left). Per
    side, patch (0 field/tread side, 1 gauge/flange side) and wheelset (2, 2, m): ``normal`` force N [N],
    ``patch_wear`` T gamma [N], contact angle ``gamma`` [rad], Hertz semi-axes ``semi_a`` (rolling) and
    ``semi_b`` [mm], creepages ``xi_x``, ``xi_y`` [-] and ``spin`` [1/mm].
    """

    lateral: np.ndarray
    vertical: np.ndarray
    wear: np.ndarray
    fy: np.ndarray
    mz: np.ndarray
    roll: np.ndarray
    delta_r: np.ndarray
    y_rail: np.ndarray
    weight: np.ndarray
    arm: np.ndarray
    normal: np.ndarray
    patch_wear: np.ndarray
    gamma: np.ndarray
    semi_a: np.ndarray
    semi_b: np.ndarray
    xi_x: np.ndarray
    xi_y: np.ndarray
    spin: np.ndarray


@dataclass(frozen=True)
class DynamicsModel:
    """A wheelset, a bogie or the full vehicle on a track, at a constant speed.

    Parameters
    ----------
    vehicle : Vehicle
        Masses, inertias, geometry, suspensions.
    kind : {"wheelset", "bogie", "vehicle"}
        ``"wheelset"``: one free wheelset (no suspension) carrying the vehicle's static wheel load;
        ``"bogie"``: one bogie frame with two wheelsets, its secondary suspension attached to a car body
        that follows the track; ``"vehicle"``: car body, two bogies, four wheelsets.
    contact : ContactField
        Contact tables along the track.
    track : TrackLayout
        Design alignment and irregularities.
    speed : float
        Forward speed ``V`` [mm/s].
    friction : float
        Wheel-rail coefficient of friction [-].
    radius : float
        Nominal rolling radius ``r0`` of the tables' wheelset [mm]: the height of the axle above the rails,
        where the primary lateral springs act (the wheelset spins at ``V`` over the mean rolling radius of its
        contacts, and each contact's own rolling radius is the lever of its lateral force about the axle).
    shear_modulus : float
        Combined shear modulus ``G`` [MPa] (steel: 82 000).
    x0 : float
        Track position of the vehicle centre at ``t = 0`` [mm].
    wheel_load : float, optional
        Static wheel load [N]; default the vehicle's.  Another value loads the car body to it
        (:meth:`Vehicle.with_wheel_load`: mass, inertias and the suspensions' static loads together), and
        ``vehicle`` is then that loaded vehicle.
    vertical : VerticalTrack, optional
        A vertical DOF per wheelset on a lumped track under it (:mod:`rpo.dynamics.vertical`); default none:
        the wheel loads are the static load and the roll balance's transfer.
    lateral : LateralTrack, optional
        A lateral DOF of the track under each wheelset (:mod:`rpo.dynamics.lateral_track`); default none:
        rigid rails.
    """

    vehicle: Vehicle
    kind: ModelKind
    contact: ContactField | FieldStack
    track: TrackLayout | LayoutStack
    speed: float
    friction: float = 0.4
    radius: float = 460.0
    shear_modulus: float = 82031.25
    x0: float = 0.0
    wheel_load: float | None = None
    vertical: VerticalTrack | None = None
    lateral: LateralTrack | None = None
    _c: dict = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.wheel_load is not None and self.wheel_load != self.vehicle.wheel_load:
            object.__setattr__(self, "vehicle", self.vehicle.with_wheel_load(self.wheel_load))
        v = self.vehicle
        if self.kind == "wheelset":
            xw, xb, parent = np.array([0.0]), np.zeros(0), np.array([-1])
        elif self.kind == "bogie":
            xw, xb, parent = np.array([v.semi_wheelbase, -v.semi_wheelbase]), np.array([0.0]), np.array([0, 0])
        elif self.kind == "vehicle":
            L, a = v.bogie_semi_spacing, v.semi_wheelbase
            xb = np.array([L, -L])
            xw, parent = np.array([L + a, L - a, -L + a, -L - a]), np.array([0, 0, 1, 1])
        else:
            raise ValueError(f"model kind must be wheelset, bogie or vehicle, got {self.kind!r}")
        nw, nb = xw.size, xb.size
        body = self.kind == "vehicle"
        n = 2 * nw + 3 * nb + (3 if body else 0)
        mass = np.concatenate(
            [
                np.tile([v.m_wheelset, v.iz_wheelset], nw),
                np.tile([v.m_bogie, v.iz_bogie, v.ix_bogie], nb),
                [v.m_carbody, v.iz_carbody, v.ix_carbody] if body else [],
            ]
        )
        Q0 = v.wheel_load
        # static vertical loads carried by the suspensions: secondary per bogie (half the car body), primary
        # per wheelset (half the bogie and its share of the body)
        Ws = 0.5 * v.m_carbody * GRAVITY
        Wp = 0.5 * (v.m_bogie * GRAVITY + Ws)
        nz = nb if v.yaw_damper_states and nb else 0
        nv = 2 * nw if self.vertical is not None else 0
        nl = nw if self.lateral is not None else 0
        delta0 = self.vertical.approach(Q0) if self.vertical is not None else 0.0
        # the tables' rise dz is relative to each station's centred wheelset: its absolute height there
        # (the sweep's z_w - dz), interpolated along x like the tables, carries the rails' vertical geometry
        level = None
        if self.vertical is not None:
            if not isinstance(self.contact, ContactField):
                raise ValueError("a vertical track needs one contact field (batched passages run without it)")
            level = np.array([sec.level for sec in self.contact.sections])
        object.__setattr__(
            self,
            "_c",
            {
                "xw": xw,
                "xb": xb,
                "x_all": np.concatenate([xw, xb, [0.0]])[:, None],
                "ell_p": (xw - xb[parent])[:, None] if nb else None,
                "ell_s": (xb if body else np.zeros(nb))[:, None],
                "parent": parent,
                "nw": nw,
                "nb": nb,
                "body": body,
                "n": n,
                "nz": nz,
                "nv": nv,
                "nl": nl,
                "delta0": delta0,
                "level": level,
                "mass": mass,
                "Q0": Q0,
                "Ws": Ws,
                "Wp": Wp,
            },
        )

    # -- layout ------------------------------------------------------------------------------------
    @property
    def masses(self) -> np.ndarray:
        """Mass or moment of inertia of every degree of freedom [t, t mm^2]."""
        return self._c["mass"]

    @property
    def n_dof(self) -> int:
        """Number of degrees of freedom (coordinates; the state adds their velocities and the internal states)."""
        return self._c["n"]

    @property
    def n_state(self) -> int:
        """Length of the state ``[q, dq/dt, z, v, dv/dt, y_t, dy_t/dt]``: twice the DOFs, one yaw-damper
        stroke per bogie if the dampers have a series stiffness, with a vertical track the wheelsets' bounce
        and their track's deflection ``v = [z_w, z_r]`` with their rates, and with a lateral track its
        displacement under each wheelset with its rate."""
        return 2 * self._c["n"] + self._c["nz"] + 2 * self._c["nv"] + 2 * self._c["nl"]

    @property
    def internal_weights(self) -> np.ndarray:
        """Weights turning the rates of the internal states (``z, v, dv/dt`` of :attr:`n_state`) into forces
        [N]: a yaw damper's stroke rate by its damping, a vertical displacement rate at 1 kN per mm/s, a
        vertical acceleration by the mass (the residual of a steady state in N)."""
        c, v = self._c, self.vehicle
        nw = c["nw"]
        weights = [np.full(c["nz"], v.yaw_damper_damping)]
        if c["nv"]:
            weights += [np.full(2 * nw, 1e3), np.full(nw, v.m_wheelset), np.full(nw, self.vertical.rail_mass)]
        if c["nl"]:
            weights += [np.full(nw, 1e3), np.full(nw, self.lateral.mass)]
        return np.concatenate(weights)

    @property
    def rotations(self) -> np.ndarray:
        """True for the coordinates that are angles (rad), False for displacements (mm)."""
        nw, nb, body = self._c["nw"], self._c["nb"], self._c["body"]
        return np.array([False, True] * nw + [False, True, True] * (nb + (1 if body else 0)))

    @property
    def wheelset_offsets(self) -> np.ndarray:
        """Positions of the wheelsets relative to the vehicle centre, leading first [mm]."""
        return self._c["xw"]

    @property
    def bogie_offsets(self) -> np.ndarray:
        """Positions of the bogie centres relative to the vehicle centre [mm]."""
        return self._c["xb"]

    def index(self, what: str, i: int = 0) -> int:
        """Index of a coordinate in the state: ``y_w``/``psi_w`` of wheelset i, ``y_b``/``psi_b``/``phi_b``
        of bogie i, ``y_c``/``psi_c``/``phi_c`` of the car body, ``z_yd`` the yaw-damper stroke of bogie i
        (left side, mm), ``z_w``/``z_r`` the vertical displacement of wheelset i and of the track under it
        (mm, + up), ``y_t`` the lateral displacement of the track under wheelset i (mm, + left)."""
        nw, nb = self._c["nw"], self._c["nb"]
        table = {
            "y_w": 2 * i,
            "psi_w": 2 * i + 1,
            "y_b": 2 * nw + 3 * i,
            "psi_b": 2 * nw + 3 * i + 1,
            "phi_b": 2 * nw + 3 * i + 2,
            "y_c": 2 * nw + 3 * nb,
            "psi_c": 2 * nw + 3 * nb + 1,
            "phi_c": 2 * nw + 3 * nb + 2,
            "z_yd": 2 * self._c["n"] + i,
            "z_w": 2 * self._c["n"] + self._c["nz"] + i,
            "z_r": 2 * self._c["n"] + self._c["nz"] + nw + i,
            "y_t": 2 * self._c["n"] + self._c["nz"] + 2 * self._c["nv"] + i,
        }
        return table[what]

    # -- physics -----------------------------------------------------------------------------------
    # Every quantity carries a trailing batch axis: the columns of ``s`` are independent states (the
    # members of a batched passage, or the perturbed states of a Jacobian), evaluated by one numpy call
    # per operation instead of one per state.
    def _contact(self, x, y, vy, psi, dpsi, track):
        """Contact geometry and creepages of all wheelsets (arrays of shape (2 sides, patch slots, m, batch))."""
        V = self.speed
        yr = y - track.alignment
        vyr = vy - V * track.dalignment
        psr = psi - track.dalignment  # yaw relative to the rails
        C = self.contact.at(x, yr)
        roll_t, rise, ddz, droll, dr = C[0], C[1], C[3], C[2], C[4]
        P = C[_NQ0:].reshape(len(PATCH_FIELDS), 2, N_PATCHES, *np.shape(x))  # (field, side, slot, wheelset, batch)
        w, gam, r, lat, a1, b1, y_rail = P[:7]
        phi_w = roll_t + track.cross_level
        dphi = droll * vyr + V * track.dcross_level
        dpsi_abs = dpsi + V * track.kappa
        cg, sg = np.cos(gam), np.sin(gam)
        # the free wheelset spins at Omega = V / r_mean, so that its longitudinal creep forces balance (no
        # traction or braking): r_mean = mean rolling radius of the loaded patches of both wheels
        r0 = 0.5 * np.sum(w * r, axis=(0, 1))
        rr = r / r0
        xi_x = 1.0 - rr - lat * dpsi_abs / V
        # wheel material at the contact, relative to the rails (docs/dynamics.md, "Creepages"): lateral
        # ydot + r phidot, vertical zdot + rho phidot, and the yaw term: on a yawed wheel the contact point
        # moves round the wheel by psi tan(gamma), where the spinning wheel's material moves vertically; its
        # projection on the contact plane turns -psi cos(gamma) into -psi / cos(gamma)
        vy_c = vyr + r * dphi
        vz_c = ddz * vyr + dphi * lat
        xi_y = (vy_c * cg + _SIGN * vz_c * sg) / V - rr * psr / cg
        spin = (-_SIGN * sg + roll_t * cg) / r0 + dpsi_abs * cg / V
        coef = (P[7], P[8], P[9], P[10])
        return w, gam, cg, sg, r, lat, a1, b1, y_rail, xi_x, xi_y, spin, coef, phi_w, dphi, dr, rise, yr

    def _forces(self, t, s: np.ndarray):
        """Generalised forces, internal-state rates and contact results at states ``s`` (n_state, batch) and
        times ``t`` (scalar or (batch,)); every result has the trailing batch axis."""
        c, v = self._c, self.vehicle
        n, nw, nb = c["n"], c["nw"], c["nb"]
        nz, nv, nl = c["nz"], c["nv"], c["nl"]
        nbatch = s.shape[1]
        q, qd, zs = s[:n], s[n : 2 * n], s[2 * n : 2 * n + nz]
        k0 = 2 * n + nz
        vs, vd = s[k0 : k0 + nv], s[k0 + nv : k0 + 2 * nv]
        yt, vt = s[k0 + 2 * nv : k0 + 2 * nv + nl], s[k0 + 2 * nv + nl :]
        V, g = self.speed, GRAVITY
        xc = self.x0 + V * np.asarray(t, dtype=float)
        # wheelsets, bogies and the car body: one track evaluation for all of them
        xs = np.broadcast_to(c["x_all"] + xc, (nw + nb + 1, nbatch))
        xw = xs[:nw]
        tr = self.track.at(xs)
        tw = _part(tr, slice(0, nw))
        yw, psw = q[0 : 2 * nw : 2], q[1 : 2 * nw : 2]
        vyw, vpw = qd[0 : 2 * nw : 2], qd[1 : 2 * nw : 2]
        F = np.zeros((n, nbatch))
        dz = np.zeros((nz, nbatch))
        # the contact sees the wheelset relative to the rails, displaced by the lateral track if there is one
        y_c, vy_c = (yw - yt, vyw - vt) if nl else (yw, vyw)
        (w, gam, cg, sg, r, lat, a1, b1, y_rail, xi_x, xi_y, spin, coef, phi_w, dphi, dr, rise, yr) = self._contact(
            xw, y_c, vy_c, psw, vpw, tw
        )
        # -- primary suspension (wheelset -> its bogie frame, or nothing for a free wheelset).  The static
        # load Wp of each wheelset's primary springs acts vertically at the bogie's spring seats: on the
        # bogie it is offset by its roll (the m g h phi term), on the wheelset by the primary deflection
        Mp_w = np.zeros((nw, nbatch))
        if nb:
            ib = 2 * nw + 3 * c["parent"]
            yb, pb, fb = q[ib], q[ib + 1], q[ib + 2]
            vyb, vpb, vfb = qd[ib], qd[ib + 1], qd[ib + 2]
            ell = c["ell_p"]
            arm = self.radius - v.h_bogie
            # the wheelset follows the track at its own position: seen from the bogie's track frame it sits
            # on the chord's offset and heading (exact through a curvature step, not kappa ell^2 / 2)
            ch = chord(_part(tr, nw + c["parent"]), tw, ell, V)
            dy = yb + ell * pb - arm * fb - ch.offset - yw
            ddy = vyb + ell * vpb - arm * vfb - ch.doffset - vyw
            dps = pb - ch.heading - psw
            Fp = 2.0 * (v.k_py * dy + v.c_py * ddy)
            Mp = 2.0 * v.k_px * v.primary_semi_span**2 * dps
            Mp_el = 2.0 * v.primary_semi_span**2 * (v.k_pz * (fb - phi_w) + v.c_pz * (vfb - dphi))
            Wp = c["Wp"]
            Mp_w = Mp_el - Wp * dy
            F[0 : 2 * nw : 2] += Fp
            F[1 : 2 * nw : 2] += Mp
            np.add.at(F, ib, -Fp)
            np.add.at(F, ib + 1, -Mp - ell * Fp)
            np.add.at(F, ib + 2, -Mp_el + arm * Fp - Wp * arm * fb)
        # -- secondary suspension (bogie -> car body, or a car body following the track)
        if nb:
            tb = _part(tr, slice(nw, nw + nb))
            ib = 2 * nw + 3 * np.arange(nb)
            yb, pb, fb = q[ib], q[ib + 1], q[ib + 2]
            vyb, vpb, vfb = qd[ib], qd[ib + 1], qd[ib + 2]
            ell = c["ell_s"]
            if c["body"]:
                k = c["n"] - 3
                ycb, pcb, fcb = q[k], q[k + 1], q[k + 2]
                vyc, vpc, vfc = qd[k], qd[k + 1], qd[k + 2]
            else:
                ycb = pcb = fcb = vyc = vpc = vfc = 0.0
            hs = v.h_secondary
            ch = chord(_part(tr, np.full(nb, nw + nb)), tb, ell, V)
            dy = (ycb + ell * pcb - (hs - v.h_carbody) * fcb - ch.offset) - (yb - (hs - v.h_bogie) * fb)
            ddy = (vyc + ell * vpc - (hs - v.h_carbody) * vfc - ch.doffset) - (vyb - (hs - v.h_bogie) * vfb)
            dps = pcb - ch.heading - pb
            ddps = vpc - ch.dheading - vpb
            d2 = v.secondary_semi_span**2
            Fs = 2.0 * (v.k_sy * dy + v.c_sy * ddy)
            Fs = Fs + v.bump_stop_force(dy)
            Ms = 2.0 * d2 * (v.k_sx * dps + v.c_yaw * ddps)
            if v.has_yaw_dampers:
                dd = v.yaw_damper_semi_span
                if zs.size:  # series stiffness: the stroke of the left damper is a state
                    Fd = v.yaw_damper_stiffness * (dd * dps - zs)
                    dz[:] = v.yaw_damper_velocity(Fd)
                else:
                    Fd = v.yaw_damper_force(dd * ddps)
                Ms = Ms + 2.0 * dd * Fd
            Mr = 2.0 * d2 * (v.k_sz * (fcb - fb) + v.c_sz * (vfc - vfb)) + v.anti_roll_stiffness * (fcb - fb)
            Ws = c["Ws"]
            F[ib] += Fs
            F[ib + 1] += Ms
            # the car body's load Ws acts on the bogie where the body's spring seat is: its lateral offset on
            # the suspension (dy) and the bogie's roll move it
            F[ib + 2] += Mr - (hs - v.h_bogie) * Fs - Ws * (dy - (hs - v.h_bogie) * fb)
            anc_b = V**2 * tb.kappa - g * tb.theta
            F[ib] -= v.m_bogie * anc_b
            F[ib + 1] -= v.iz_bogie * V**2 * tb.dkappa
            if c["body"]:
                tc = _part(tr, nw + nb)
                F[k] += -Fs.sum(axis=0) - v.m_carbody * (V**2 * tc.kappa - g * tc.theta)
                F[k + 1] += np.sum(-Ms - ell * Fs, axis=0) - v.iz_carbody * V**2 * tc.dkappa
                F[k + 2] += np.sum(-Mr + (hs - v.h_carbody) * Fs + Ws * (v.h_carbody - hs) * fcb, axis=0)
        # -- wheel-rail contact: loads, normal and creep forces, two passes (load transfer, creep lift)
        # roll balance of each wheelset about its axle centre (docs/vehicles.md, "Wheel loads"):
        # sum_s Q_s l_s + sum_k r_k F_y,k + M_primary = 0, with l_s the load-weighted contact arm of wheel s;
        # Q0 (l_L + l_R) is the moment of the primary load about the contacts when these are not symmetric
        # about the wheelset centre (a displaced wheelset's load leans toward the wheel it moved to)
        Q0 = c["Q0"]
        dv = np.zeros((2 * nv, nbatch))
        if nv:
            Q0, dv = self._vertical(xw, rise, yr, vs, vd)
        arms = np.sum(w * lat, axis=1)  # (2 sides, m, batch)
        spacing = arms[0] - arms[1]  # l_L - l_R (m, batch)
        offset = Q0 * (arms[0] + arms[1])
        mom = np.zeros((nw, nbatch))
        Ft = np.zeros_like(gam)
        for _ in range(2):
            dQ = -(mom + Mp_w + offset) / spacing
            Q = Q0 + _SIDE * dQ  # (2, m, batch)
            Q = np.maximum(Q, 0.0)
            N = np.maximum((w * Q[:, None] - _SIGN * Ft * sg) / cg, 0.0)
            cube = np.cbrt(N)
            cf = creep_forces(xi_x, xi_y, spin, N, a1 * cube, b1 * cube, self.friction, self.shear_modulus, coef)
            Ft = cf.fy
            FY = -_SIGN * N * sg + cf.fy * cg  # on the wheel, track frame (2, 2, m, batch)
            fy_sum = FY.sum(axis=(0, 1))
            mom = np.sum(r * FY, axis=(0, 1))  # the lateral forces act r below the axle
        mz = np.sum(-lat * cf.fx + cf.mz * cg, axis=(0, 1))
        fy_tot = fy_sum - tw.cross_level * Q.sum(axis=0)
        anc_w = V**2 * tw.kappa - g * tw.theta
        F[0 : 2 * nw : 2] += fy_tot - v.m_wheelset * anc_w
        F[1 : 2 * nw : 2] += mz - v.iz_wheelset * V**2 * tw.dkappa
        dl = np.zeros((2 * nl, nbatch))
        if nl:  # the track under each wheelset carries the contact forces' reaction
            lt = self.lateral
            dl = np.concatenate([vt, (-fy_tot - lt.stiffness * yt - lt.damping * vt) / lt.mass])
        patch_wear = np.abs(cf.fx * xi_x) + np.abs(cf.fy * xi_y)
        res = WheelsetForces(
            lateral=-_SIDE * FY.sum(axis=1),
            vertical=Q,
            wear=patch_wear.sum(axis=1),
            fy=fy_tot,
            mz=mz,
            roll=phi_w,
            delta_r=dr,
            y_rail=y_rail,
            weight=w,
            arm=arms,
            normal=N,
            patch_wear=patch_wear,
            gamma=gam,
            semi_a=a1 * cube,
            semi_b=b1 * cube,
            xi_x=xi_x,
            xi_y=xi_y,
            spin=spin,
        )
        return F, np.concatenate([dz, dv, dl]), res

    def _vertical(self, x, rise, yr, vs, vd):
        """Wheel loads of the vertical model (per wheel, both wheels alike) and the rates of ``[z, dz/dt]``.

        The penetration of the Hertz springs grows with the rails' rise under the wheelset relative to the
        plain rail (the first station's table at the same ``y_w``) and the track's deflection, and shrinks
        with the wheelset's bounce; the bogie frame above is held at its static height.
        """
        c, v, vt = self._c, self.vehicle, self.vertical
        nw = c["nw"]
        plain = self.contact.sections[0]
        stations = self.contact.x if len(self.contact.x) > 1 else np.array([0.0])
        height = rise + np.interp(x, stations, c["level"])
        height_plain = np.interp(yr, plain.y_w, plain.dz) + c["level"][0]
        zw, zr = vs[:nw], vs[nw:]
        vw, vr = vd[:nw], vd[nw:]
        Q = vt.wheel_load(c["delta0"] + (height - height_plain) + zr - zw)
        dyn = 2.0 * (Q - c["Q0"])  # dynamic part of the wheelset's load
        acc_w = (dyn - 2.0 * (v.k_pz * zw + v.c_pz * vw)) / v.m_wheelset
        acc_r = (-dyn - vt.stiffness * zr - vt.damping * vr) / vt.rail_mass
        return Q, np.concatenate([vd, acc_w, acc_r])

    def rhs(self, t, s: np.ndarray) -> np.ndarray:
        """Time derivative of the state ``s = [q, dq/dt, z, v, dv/dt, y_t, dy_t/dt]`` (``z``: the yaw dampers'
        strokes, if any; ``v``: the vertical displacements of wheelsets and track, with a vertical track;
        ``y_t``: the lateral track's displacements, with a lateral track).

        ``s`` of shape (n_state,) or (n_state, batch): each column a state (at the time ``t``, or at its own
        time if ``t`` has shape (batch,)); the result has the shape of ``s``."""
        s = np.asarray(s, dtype=float)
        S = s if s.ndim == 2 else s[:, None]
        F, dz, _ = self._forces(t, S)
        n = self._c["n"]
        out = np.concatenate([S[n : 2 * n], F / self._c["mass"][:, None], dz])
        return out if s.ndim == 2 else out[:, 0]

    def outputs(self, t, s: np.ndarray) -> tuple[np.ndarray, WheelsetForces]:
        """Accelerations ``d2q/dt2`` and the contact results at one instant (or, ``s`` of shape (n_state,
        batch), of every column: the results then have the trailing batch axis)."""
        s = np.asarray(s, dtype=float)
        if s.ndim == 2:
            F, _, res = self._forces(t, s)
            return F / self._c["mass"][:, None], res
        F, _, res = self._forces(t, s[:, None])
        one = WheelsetForces(*(getattr(res, f.name)[..., 0] for f in fields(WheelsetForces)))
        return F[:, 0] / self._c["mass"], one


def stack_models(models: list[DynamicsModel]) -> DynamicsModel:
    """One model whose batch column ``j`` is ``models[j]``: the passages of one vehicle at one speed over
    layouts of one alignment (their irregularity seeds) and contact fields on one ``y_w`` grid (their rails,
    station spacings), evaluated together by :meth:`DynamicsModel.rhs` with states of shape (n_state, len(models)).

    Raises
    ------
    ValueError
        The models differ in anything but their track irregularities and contact fields, or have a vertical
        track.
    """
    first = models[0]
    shared = [f.name for f in fields(DynamicsModel) if f.init and f.name not in ("contact", "track")]
    for m in models[1:]:
        differ = [name for name in shared if getattr(m, name) != getattr(first, name)]
        if differ:
            raise ValueError(
                f"batched passages must share the model but for track and contact; they differ in {differ}"
            )
    if first.vertical is not None:
        raise ValueError("batched passages run without a vertical track")
    return replace(
        first,
        contact=FieldStack(tuple(m.contact for m in models)),
        track=LayoutStack(tuple(m.track for m in models)),
    )
