"""The switch panel as a continuously varying rail: geometry, routes, and a contact field whose patches are
physical contacts (matched by body and position, never blended with another contact or a placeholder)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from rpo.contact.sweep import contact_sweep
from rpo.dynamics.tables import (
    _JUMP,
    N_PATCHES,
    PATCH_FIELDS,
    ContactField,
    SectionTable,
    contact_field,
    contact_fields,
)
from rpo.dynamics.turnout import CN60_NO12, CURVATURE_RAMP, route_layout, switch_panel, switch_rail_profile
from rpo.dynamics.verify import FieldTask, TrackCase, build_field, contact_field_for
from rpo.errors import SolveError
from rpo.problem.loader import load_problem
from rpo.profiles import generators as gen
from rpo.track import parse_cant

W, G = PATCH_FIELDS.index("weight"), PATCH_FIELDS.index("gamma")


def test_switch_geometry_follows_the_switch_radius():
    g = CN60_NO12
    # the stock rail leaves the route's gauge line as the 350 m switch curve leaves its tangent: s = x^2 / 2R
    assert float(g.offset(5000.0)) == pytest.approx(5000.0**2 / (2 * 350e3))
    # the panel ends where the blade has its full 72 mm top; the lowering is 0 from 50 mm top width
    assert float(g.width(g.length)) == pytest.approx(72.0, abs=1e-9)
    assert float(g.lowering_at(g.length)) == 0.0
    assert np.all(np.diff(g.lowering_at(np.linspace(0.0, g.length, 50))) <= 1e-12)  # the blade only rises
    # the diverging route's lead curve: R atan(1/12) = 29.1 m
    assert g.lead_curve_length == pytest.approx(350e3 * np.arctan(1 / 12))


def test_switch_sections_envelope():
    """Before the toe the running rail; at 20 mm top width the stock crown moved field-ward by the offset and
    the blade standing lowered on the gauge side; at the panel's end the running rail again on the gauge side."""
    rail, cant = gen.rail_cn60(), parse_cant("1:40")
    y = np.linspace(-30.0, 30.0, 61)
    assert switch_rail_profile(rail, CN60_NO12, -1.0, cant, 16.0) is rail
    end = switch_rail_profile(rail, CN60_NO12, CN60_NO12.length, cant, 16.0)
    gauge = y > 0.0  # the blade (full head, no lowering) carries the gauge side
    assert np.allclose(end.height(y[gauge]), rail.height(y[gauge]), atol=1e-6)
    x = float(np.sqrt(2 * 350e3 * 20.0))  # offset 20 mm: the undercut has run out, width = offset
    p = switch_rail_profile(rail, CN60_NO12, x, cant, 16.0)
    s, h = float(CN60_NO12.offset(x)), float(CN60_NO12.lowering_at(x))
    assert float(p.height(-s)) == pytest.approx(float(rail.height(0.0)), abs=1e-3)  # stock crown at -s
    assert float(p.height(30.0)) == pytest.approx(float(rail.height(30.0)) - h, abs=1e-3)  # lowered blade


def test_diverging_route_is_the_lead_curve_toward_the_turnouts_hand():
    lay = route_layout(200e3, 100e3, "diverging", "right")
    arc = CN60_NO12.lead_curve_length
    st = lay.at(np.array([50e3, 100e3 + CURVATURE_RAMP + 1.0, 100e3 + arc - 1.0, 100e3 + arc + CURVATURE_RAMP + 1.0]))
    assert st.kappa == pytest.approx([0.0, -1 / 350e3, -1 / 350e3, 0.0])  # right-hand: a right curve
    assert np.all(st.theta == 0.0)  # no cant in a turnout
    assert np.all(route_layout(200e3, 100e3, "through", "right").at(np.array([120e3])).kappa == 0.0)
    through = TrackCase(lay, "turnout", 100e3, "right", "through")
    diverging = TrackCase(lay, "turnout", 100e3, "right", "diverging")
    # the wheels meet the straight blade on the right rail on the through route, the curved one on the left
    assert (through.blade_side, diverging.blade_side) == ("right", "left")
    assert diverging.zone == pytest.approx((100e3, 100e3 + arc))
    assert through.zone == pytest.approx((100e3, 100e3 + CN60_NO12.length))


def test_chord_is_the_exact_integral_of_the_curvature():
    """The suspension chord across the lead curve's curvature step: heading and offset equal the single and
    double integral of the curvature (adaptive quadrature to 1e-10 relative), where kappa ell^2 / 2 with
    the curvature at one end is off by up to ell^2 / 2R; the rates equal a central difference along x."""
    from scipy.integrate import quad

    lay = route_layout(200e3, 100e3, "diverging", "right")
    V = 13.9e3

    def kappa(u: float) -> float:
        return float(lay.at(np.array([u])).kappa[0])

    for x, ell in ((95e3, 9.5e3), (100.3e3, 9.5e3), (110e3, -9.5e3), (125e3, 9.5e3), (100e3 + 1.2e3, -1.25e3)):
        ends = [100e3, 100e3 + CURVATURE_RAMP]
        head = quad(kappa, x, x + ell, points=ends, limit=200, epsabs=0.0, epsrel=1e-10)[0]
        off = quad(lambda s, e=x + ell: (e - s) * kappa(s), x, x + ell, points=ends, limit=200, epsrel=1e-10)[0]
        ch = lay.chord(np.array([x]), np.array([ell]), V)
        assert float(ch.heading[0]) == pytest.approx(head, rel=1e-8, abs=1e-15)
        assert float(ch.offset[0]) == pytest.approx(off, rel=1e-8, abs=1e-9)
        h = 1.0  # mm: the integrals are C1 in x, a central difference is exact to O(h^2 kappa')
        up, dn = lay.chord(np.array([x + h]), np.array([ell]), V), lay.chord(np.array([x - h]), np.array([ell]), V)
        d_off, d_head = (up.offset[0] - dn.offset[0]) / (2 * h), (up.heading[0] - dn.heading[0]) / (2 * h)
        assert float(ch.doffset[0]) == pytest.approx(V * float(d_off), rel=1e-5, abs=1e-6)
        assert float(ch.dheading[0]) == pytest.approx(V * float(d_head), rel=1e-5, abs=1e-12)
    # on the circle the chord is the circle's: kappa ell^2 / 2 and kappa ell
    ch = lay.chord(np.array([110e3]), np.array([9.5e3]), V)
    assert float(ch.offset[0]) == pytest.approx(-(9.5e3**2) / (2 * 350e3), rel=1e-12)
    assert float(ch.heading[0]) == pytest.approx(-9.5e3 / 350e3, rel=1e-12)


def _station(gamma: float, y_wheel: float, present: bool = True, weight: float = 1.0) -> SectionTable:
    """A station with one contact (left wheel, slot 0) of the given angle and wheel position, 5 grid nodes."""
    n = 5
    p = np.zeros((len(PATCH_FIELDS), 2, N_PATCHES, n))
    p[G] = 0.03
    p[G, 0, 0] = gamma
    p[W, :, 0] = weight if present else 0.0
    pres = np.zeros((2, N_PATCHES, n), dtype=bool)
    pres[:, 0] = True
    pres[0, 0] = present
    yw = np.zeros((2, N_PATCHES, n))
    yw[0, 0] = y_wheel
    z = np.zeros(n)
    return SectionTable("s", np.linspace(-2.0, 2.0, n), z, z, z, z, z, p, pres, yw, 0.0)


def test_a_contact_jump_is_a_step_never_a_blend():
    """Slot 0 holds a flange contact (γ 0.9) at one station and a tread contact 20 mm away on the wheel
    (γ 0.03) at the next: across the interval γ is one or the other, never between; the load share is
    continuous (mean at the middle)."""
    f = ContactField(np.array([0.0, 100.0]), (_station(0.9, 30.0, weight=1.0), _station(0.03, 10.0, weight=0.5)))
    rows = 5 + np.ravel_multi_index((np.array([G, W]), 0, 0), (len(PATCH_FIELDS), 2, N_PATCHES))
    x = np.array([1.0, 49.9, 50.1, 99.0])
    g, w = f.at(x, np.zeros(4))[rows]
    assert g == pytest.approx([0.9, 0.9, 0.03, 0.03])
    assert w == pytest.approx([0.995, 0.7505, 0.7495, 0.505])  # linear in x throughout
    # the same contact moved less than the jump threshold: blended (it is one contact)
    f = ContactField(np.array([0.0, 100.0]), (_station(0.9, 30.0), _station(0.7, 30.0 - 0.5 * _JUMP)))
    assert f.at(np.array([50.0]), np.zeros(1))[rows[0]] == pytest.approx([0.8])


def test_a_placeholder_is_never_blended():
    """A contact absent at the next station fades out through its load share, its geometry held."""
    f = ContactField(np.array([0.0, 100.0]), (_station(0.9, 30.0), _station(0.0, 0.0, present=False)))
    rows = 5 + np.ravel_multi_index((np.array([G, W]), 0, 0), (len(PATCH_FIELDS), 2, N_PATCHES))
    g, w = f.at(np.array([25.0, 75.0]), np.zeros(2))[rows]
    assert g == pytest.approx([0.9, 0.9]) and w == pytest.approx([0.75, 0.25])


def test_a_field_crosses_processes_as_its_stations():
    """The interval tables are derived where a lookup needs them: a pickled field carries its stations only,
    and the field it unpickles to looks up the same values (here two jumps: four intervals' ends)."""
    import pickle

    f = ContactField(np.array([0.0, 100.0, 200.0]), (_station(0.9, 30.0), _station(0.03, 10.0), _station(0.0, 0.0)))
    before = len(pickle.dumps(f))
    x, y = np.array([10.0, 60.0, 150.0]), np.array([-1.0, 0.3, 1.9])
    want = f.at(x, y)
    assert f.data.shape[0] == 4 and len(pickle.dumps(f)) == before  # computed, and not pickled
    g = pickle.loads(pickle.dumps(f))
    assert "_intervals" not in vars(g)
    assert np.array_equal(g.at(x, y), want) and np.array_equal(g.nodes, f.nodes)


@pytest.fixture(scope="module")
def worn_pair():
    from pathlib import Path

    from rpo.problem import load_problem

    return load_problem(Path(__file__).resolve().parents[1] / "problems" / "lma_cn60_worn.yaml").pair()


@pytest.mark.parametrize("route", ["through", "diverging"])
def test_switch_field_patches_are_physical_contacts(worn_pair, route):
    """On the worn CN60 switch (either route, 200 mm and 400 mm stations, y_w every 0.5 mm): the coarse
    field's stations are the fine one's, and the coarse field is exactly the one built at its spacing alone
    (its contacts continue along its own stations: a run's verdict does not depend on its convergence pair);
    wherever a slot holds a contact at both ends of an interval it is the same contact (moved <= the jump
    threshold on the wheel) or the interval is split at a contact jump; between stations no patch's contact
    angle leaves the range of its own ends."""
    y_w = np.round(np.arange(-12, 13) * 0.5, 10)
    case = TrackCase(route_layout(200e3, 100e3, route, "right"), "turnout", 100e3, "right", route)
    fields = build_field(FieldTask("old", worn_pair, case, y_w, 54.6e3, (400.0, 200.0)))
    fine, coarse = fields[200.0], fields[400.0]
    assert set(coarse.x) <= set(fine.x) and len(fine.x) > 1.8 * len(coarse.x)
    alone = contact_field_for(worn_pair, replace(case, spacing=400.0), y_w, 54.6e3)
    assert np.array_equal(coarse.data, alone.data) and np.array_equal(coarse.nodes, alone.nodes)
    reverse = build_field(FieldTask("old", worn_pair, case, y_w, 54.6e3, (200.0, 400.0)))  # asked finest first
    assert np.array_equal(reverse[400.0].data, alone.data) and np.array_equal(reverse[200.0].data, fine.data)
    S = fine.sections
    for k in range(len(S) - 1):
        a, b = S[k], S[k + 1]
        moved = a.present & b.present & (np.abs(a.y_wheel - b.y_wheel) > _JUMP)
        split = np.any(np.isclose(fine.nodes, 0.5 * (fine.x[k] + fine.x[k + 1]), rtol=0.0, atol=1e-6))
        assert split == moved.any()
        # between the stations (off the split), every patch's γ lies within its ends' values
        xs = fine.x[k] + np.array([0.2, 0.45, 0.55, 0.8]) * (fine.x[k + 1] - fine.x[k])
        ga, gb = a.patches[G], b.patches[G]
        held = np.where(a.present & ~b.present, ga, np.where(b.present & ~a.present, gb, np.nan))
        for xi in xs:
            vals = fine.at(np.full(y_w.size, xi), y_w)[5:].reshape(len(PATCH_FIELDS), 2, N_PATCHES, -1)
            g = vals[G]
            lo, hi = np.minimum(ga, gb), np.maximum(ga, gb)
            assert np.all((g >= lo - 1e-12) & (g <= hi + 1e-12))  # linear interpolation of one contact
            one_end = np.isfinite(held)
            assert np.allclose(g[one_end], held[one_end])  # a contact with a placeholder: its own geometry


def test_summary_spread_verdict_and_convergence():
    """Seed means, ranges and per-seed ratios; the verdict names the worse criterion; the convergence pair
    compares the ratios at the two spacings on the seeds run at both."""
    from types import SimpleNamespace

    from rpo.dynamics.vehicle import MANCHESTER
    from rpo.dynamics.verify import CRITERIA, METRICS, PassageResult, summarise

    lay = route_layout(200e3, 100e3, "through", "right")

    def result(rail, seed, spacing, wear):
        case = TrackCase(lay, "turnout", 100e3, "right", "through", spacing=spacing)
        p = SimpleNamespace(rail=rail, seed=seed, case=case, speed=120 / 3.6e-3, vertical=None)
        m = {side: {k: 1.0 for k in METRICS} for side in ("left", "right")}
        m["right"]["mean_wear_index_n"] = wear
        return PassageResult(p, np.zeros(1), {}, m, 1.0, 10)

    res = [result("old", s, 100.0, 10.0) for s in (1, 2)]
    res += [result("new", 1, 100.0, 12.0), result("new", 2, 100.0, 8.0)]
    res += [result("old", 1, 50.0, 10.0), result("new", 1, 50.0, 12.3)]
    s = summarise(res, [], MANCHESTER, 0.4, 100.0, 50.0)
    v = s["routes"]["through"]["right"]["mean_wear_index_n"]
    assert (v["old"], v["new"], v["ratio"]) == pytest.approx((10.0, 10.0, 1.0))
    assert v["ratio_range"] == pytest.approx([0.8, 1.2]) and v["seeds"] == [1, 2]
    assert s["verdict"]["new_no_worse"]  # seed means equal: no worse
    c = s["convergence"]
    assert c["spacing_mm"] == [100.0, 50.0] and c["seeds"] == [1]
    assert c["ratios"]["through"]["right"]["mean_wear_index_n"] == pytest.approx([1.2, 1.23])
    assert c["change_pct"]["through"]["right"]["mean_wear_index_n"] == pytest.approx(2.5)
    assert c["converged"] and c["largest_change_pct"] == pytest.approx(2.5)
    assert set(c["ratios"]["through"]["left"]) == set(CRITERIA)
    assert s["left_out"] and s["vehicle"]["source"]
    # the ratio is that of the seed means the verdict compares (old 10, 5 -> 7.5; new 12, 4 -> 8: worse, 1.067),
    # not the mean of the per-seed ratios (1.2, 0.8 -> 1.0), which would call a worse criterion even
    res = [result("old", 1, 100.0, 10.0), result("old", 2, 100.0, 5.0)]
    res += [result("new", 1, 100.0, 12.0), result("new", 2, 100.0, 4.0)]
    v = summarise(res, [], MANCHESTER, 0.4, 100.0, None)["routes"]["through"]["right"]["mean_wear_index_n"]
    assert v["ratio"] == pytest.approx(8.0 / 7.5) and v["ratio_range"] == pytest.approx([0.8, 1.2])


def test_roll_iteration_settles_next_to_a_blade_corner():
    """On the worn rails 5.275 m past the toe the flange lies against the blade's gauge corner at y_w = 10.8 mm:
    F = g_left - g_right steps there by ~1e-5 mm, the secant steps close the bracket only linearly, and the
    safeguarded iteration used to stop after 30 iterations with the bracket ~1e-9 rad wide (the 25 mm stations
    of the through route failed).  The roll found is continuous with its neighbours."""
    lp = load_problem(Path(__file__).resolve().parents[1] / "problems" / "lma_cn60_worn.yaml")
    pair = switch_panel(lp.pair(), "right", np.array([5275.0]), CN60_NO12)[0]
    y_w = np.round(0.1 * np.arange(-120, 201), 10)
    tab = contact_sweep(pair, y_w)
    k = int(np.argmin(np.abs(tab.y_w - 10.8)))
    # the roll moves ~1e-4 rad per 0.1 mm of y_w here; a wrong root would sit on another branch (~1e-3 off)
    assert abs(tab.roll[k] - 0.5 * (tab.roll[k - 1] + tab.roll[k + 1])) < 2e-4


def test_a_field_needs_one_position_name_and_blade_per_station(worn_pair):
    """Stations, positions, names and blade classifiers come one per station, and a chain of stations is
    increasing: found before any station is swept."""
    y_w = np.round(np.arange(-4, 5) * 0.5, 10)
    with pytest.raises(SolveError, match="1 stations need 1 positions"):
        contact_field([worn_pair], [0.0, 100.0], y_w, 54.6e3)
    with pytest.raises(SolveError, match="names"):
        contact_field([worn_pair], [0.0], y_w, 54.6e3, names=["a", "b"])
    with pytest.raises(SolveError, match="increasing"):
        contact_fields([worn_pair, worn_pair], [0.0, 100.0], y_w, 54.6e3, chains=[[1, 0]])
