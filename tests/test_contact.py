"""Forward contact: analytic cone-on-cylinder geometry, symmetry, rigid-motion invariance, multi-point contact."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import fsolve

from rpo.contact.pair import WheelRailPair
from rpo.contact.sweep import contact_jumps, contact_sweep, default_y_w
from rpo.errors import ContactError
from rpo.profiles.profile import Profile
from rpo.track import Track, Wheelset

R_RAIL = 20.0  # crown radius of the cylinder rail [mm]
R0 = 460.0


def cone_wheel(t: float) -> Profile:
    y = np.arange(-60.0, 40.0, 0.05)
    return Profile(y, t * y, "wheel", f"cone {t}")


def cylinder_rail(radius: float = R_RAIL) -> Profile:
    y = np.arange(-radius + 0.01, radius - 0.01, 0.01)
    return Profile(y, -(radius - np.sqrt(radius**2 - y**2)), "rail", f"cylinder R{radius}")


def exact_cone_on_cylinder(t: float, y_w: float, pair: WheelRailPair) -> tuple[float, float]:
    """Independent closed-form tangency of two cone generators with two circles: (delta_r, roll).

    Each wheel generator is a straight line in the wheelset frame; after the rigid motion
    (roll, y_w, z_w) it must be tangent to its rail circle: the distance from the circle centre to
    the line equals the radius.  Two equations in (roll, z_w), solved to machine precision.
    """
    ws = pair.wheelset
    T = ws.taping_half_distance

    def centre(side: str) -> np.ndarray:
        pl = pair.rail_placement(side)
        return np.array(pl.to_track(np.array(0.0), np.array(-R_RAIL)), dtype=float)

    def line(side: str, roll: float, z_w: float):
        s = 1.0 if side == "left" else -1.0
        c, sn = np.cos(roll), np.sin(roll)
        rot = np.array([[c, -sn], [sn, c]])
        p0 = rot @ np.array([s * T, -R0]) + np.array([y_w, z_w])  # wheel point y = 0
        d = rot @ np.array([-s, -t])  # d(point)/dy along the generator
        return p0, d / np.linalg.norm(d), np.linalg.norm(np.array([-s, -t]))

    def residual(x):
        out = []
        for side in ("left", "right"):
            p0, d, _ = line(side, *x)
            n = np.array([-d[1], d[0]])
            if n[1] < 0:
                n = -n  # normal pointing up, away from the rail
            out.append(np.dot(p0 - centre(side), n) - R_RAIL)
        return out

    roll, z_w = fsolve(residual, [0.0, R0], xtol=1e-13)
    radii = []
    for side in ("left", "right"):
        p0, d, scale = line(side, roll, z_w)
        foot = np.dot(centre(side) - p0, d) / scale  # wheel coordinate y of the tangency point
        radii.append(R0 + t * foot)
    return radii[0] - radii[1], roll


@pytest.mark.parametrize("t", [0.025, 0.05, 0.1])
def test_cone_on_cylinder_matches_closed_form(t):
    pair = WheelRailPair.symmetric(
        cone_wheel(t), cylinder_rail(), Track(cant=0.0), Wheelset(radius_left=R0, radius_right=R0)
    )
    y_w = np.array([-10.0, -4.0, -1.0, 0.5, 3.0, 7.0, 10.0])
    tab = contact_sweep(pair, y_w)
    for k, y in enumerate(y_w):
        dr, roll = exact_cone_on_cylinder(t, y, pair)
        # the rail table is piecewise linear every 0.005 mm, so the rail contact point is resolved to
        # half a cell (0.0025 mm); on the wheel this moves the radius by t * 0.0025 <= 2.5e-4 mm per wheel
        assert tab.delta_r[k] == pytest.approx(dr, abs=5e-4 * max(t / 0.05, 1.0))
        assert tab.roll[k] == pytest.approx(roll, abs=1e-6)
    # first-order cone formula ΔR = 2 t y_w neglects the roll: rolling by φ ≈ ΔR/(2a) (a ≈ 718 mm, half the
    # contact-point spacing) moves both contacts laterally by (r0 + R) φ, so ΔR = 2 t y_w / (1 - q) with
    # q = t (r0 + R) / a: +3.3 % at t = 0.05.  The estimate is first order in q, hence the 5 % relative slack.
    rel = tab.delta_r[y_w != 0] / (2 * t * y_w[y_w != 0]) - 1.0
    q = t * (R0 + R_RAIL) / 717.5
    np.testing.assert_allclose(rel, q / (1 - q), rtol=0.05)
    np.testing.assert_allclose(tab.gamma_left - tab.roll, np.arctan(t), atol=1e-12)


def test_symmetric_pair_gives_odd_delta_r_and_mirrored_positions():
    wheel = cone_wheel(0.05)
    # a non-circular convex rail (two radii) so that contact positions move non-trivially
    y = np.arange(-20.0, 20.0, 0.01)
    z = -(y**2) / 600.0 - np.where(y > 0, y**4 / 1.0e4, y**4 / 2.0e4)
    rail = Profile(y, z, "rail", "two-radius")
    pair = WheelRailPair.symmetric(wheel, rail, Track(cant=float(np.arctan(1 / 40))))
    tab = contact_sweep(pair)
    flip = slice(None, None, -1)
    assert np.allclose(tab.y_w, -tab.y_w[flip])
    # symmetry is exact up to the roll iteration tolerance (1e-10 mm) and the rail table cell (5e-3 mm)
    np.testing.assert_allclose(tab.delta_r, -tab.delta_r[flip], atol=1e-4)
    np.testing.assert_allclose(tab.roll, -tab.roll[flip], atol=1e-7)
    np.testing.assert_allclose(tab.y_rail_left, tab.y_rail_right[flip], atol=5e-3)
    np.testing.assert_allclose(tab.y_wheel_left, tab.y_wheel_right[flip], atol=5e-3)
    np.testing.assert_allclose(tab.dz, tab.dz[flip], atol=1e-6)
    assert np.all(np.diff(tab.delta_r) > 0)


def test_rigid_motion_of_profiles_changes_nothing():
    wheel = cone_wheel(0.04)
    rail = cylinder_rail(15.0)
    base = contact_sweep(WheelRailPair.symmetric(wheel, rail), np.array([-5.0, 0.0, 2.0, 5.0]))
    # track placement: the rail is placed by its gauge point and top, whatever its file origin
    moved = contact_sweep(WheelRailPair.symmetric(wheel, rail.shifted(3.0, -7.0)), base.y_w)
    np.testing.assert_allclose(moved.delta_r, base.delta_r, atol=1e-9)
    np.testing.assert_allclose(moved.y_rail_left, base.y_rail_left + 3.0, atol=1e-6)
    # assembled placement: moving wheel and rail together in the common frame changes nothing
    asm = dict(placement="assembled", track=Track(cant=0.0))
    rail_a = rail.shifted(-32.5 + 15.0, 0.0)  # gauge face near the common frame's -32.5 line
    a0 = contact_sweep(WheelRailPair.symmetric(wheel, rail_a, **asm), base.y_w)
    # vertical: up by 1 mm in the common frame is z + 1 for the rail, and for the wheel a 1 mm smaller radius
    # increase over a 1 mm larger nominal radius (the axle moves with the frame)
    ws_up = Wheelset(radius_left=R0 + 1.0, radius_right=R0 + 1.0)
    a1 = contact_sweep(
        WheelRailPair.symmetric(wheel.shifted(0.0, -1.0), rail_a.shifted(0.0, 1.0), wheelset=ws_up, **asm),
        base.y_w,
    )
    np.testing.assert_allclose(a1.delta_r, a0.delta_r, atol=1e-9)
    np.testing.assert_allclose(a1.z_rail_left, a0.z_rail_left + 1.0, atol=1e-6)
    # lateral: 2 mm toward the centre in both side frames, with the frame origins 2 mm further out
    ws = Wheelset(flange_back=1360.0 + 4.0)
    a2 = contact_sweep(
        WheelRailPair.symmetric(wheel.shifted(2.0, 0.0), rail_a.shifted(2.0, 0.0), wheelset=ws, **asm),
        base.y_w,
    )
    np.testing.assert_allclose(a2.delta_r, a0.delta_r, atol=1e-9)
    np.testing.assert_allclose(a2.y_rail_left, a0.y_rail_left + 2.0, atol=1e-6)


def test_two_point_contact_is_flagged_and_jump_reported():
    # a hollow-worn cone (radius dip of 0.3 mm over ~6 mm) on a R300 crown: the contact sits on one
    # shoulder of the hollow, then jumps across it; at the jump both shoulders touch (two-point contact)
    y = np.arange(-50.0, 40.0, 0.05)
    wheel = Profile(y, 0.025 * y - 0.3 * np.exp(-(((y - 14.0) / 6.0) ** 2)), "wheel", "hollow cone")
    yr = np.arange(-30.0, 30.0, 0.01)
    rail = Profile(
        yr,
        -(300.0 - np.sqrt(300.0**2 - yr**2)) - np.where(np.abs(yr) > 20, (np.abs(yr) - 20) ** 2 / 4, 0),
        "rail",
        "R300 crown",
    )
    tab = contact_sweep(WheelRailPair.symmetric(wheel, rail, Track(cant=0.0)), np.arange(-6.0, 6.01, 0.1))
    assert tab.n_contact_left.max() >= 2
    jumps = contact_jumps(tab)
    assert len(jumps) >= 2  # one per rail (symmetric pair)
    # the gap of every secondary point is within the tolerance
    pts = tab.points("left")
    assert np.nanmax(pts.gap[:, 1:]) <= 0.01


def test_default_sweep_is_241_positions():
    y = default_y_w()
    assert y.size == 241 and y[0] == -12.0 and y[-1] == 12.0 and np.allclose(np.diff(y), 0.1)


def test_wheel_off_the_rail_is_a_clear_error():
    narrow = cylinder_rail(20.0)
    with pytest.raises(ContactError, match="does not overlap"):
        contact_sweep(
            WheelRailPair.symmetric(cone_wheel(0.05), narrow, wheelset=Wheelset(flange_back=1000.0)),
            np.array([0.0]),
        )


def test_a_roll_guess_finds_the_same_contact():
    """contact_sweep started from a guess of the rolls (a switch panel's neighbouring station) finds the same
    root as from its own start: the rolls agree to the iteration's tolerance (gap difference 1e-8 mm over a slope
    of ~1500 mm/rad: ~1e-11 rad; asserted 1e-9 rad), hence the same contact points and rolling radii."""
    from pathlib import Path

    from rpo.problem import load_problem

    pair = load_problem(Path(__file__).resolve().parents[1] / "problems" / "lma_cn60_worn.yaml").pair()
    y_w = np.round(np.arange(-80, 81) * 0.1, 10)
    cold = contact_sweep(pair, y_w, gap_tolerance=0.1)
    warm = contact_sweep(pair, y_w, gap_tolerance=0.1, roll_guess=cold.roll + 2e-4 * np.sign(y_w + 0.05))
    assert np.max(np.abs(warm.roll - cold.roll)) < 1e-9
    assert np.allclose(warm.y_rail_left, cold.y_rail_left, atol=1e-6)
    assert np.allclose(warm.delta_r, cold.delta_r, atol=1e-6)
