"""The compiled model (rpo.dynamics.compiled): the numpy model's right-hand side to rounding, a finite exact
Jacobian, and CVODES passages that agree with RK45's to the integrators' accuracy."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from rpo.dynamics.compiled import compiled_field, compiled_rhs
from rpo.dynamics.lateral_track import LateralTrack
from rpo.dynamics.model import DynamicsModel
from rpo.dynamics.simulate import simulate
from rpo.dynamics.tables import contact_field
from rpo.dynamics.track import curve_layout
from rpo.dynamics.turnout import route_layout
from rpo.dynamics.vehicle import MANCHESTER, vehicle_by_name
from rpo.dynamics.verify import FieldTask, TrackCase, build_field
from rpo.errors import SolveError

TOE = 100e3


@pytest.fixture(scope="module")
def setting():
    """The worn CN60 switch panel's diverging route (stations every 400 mm, y_w every 0.5 mm), its plain rail
    as a one-station field, and the EMU car."""
    from rpo.problem import load_problem

    pair = load_problem(Path(__file__).resolve().parents[1] / "problems" / "lma_cn60_worn.yaml").pair()
    emu = vehicle_by_name("emu_crh380a")
    y_w = np.round(np.arange(-24, 41) * 0.5, 10)
    case = TrackCase(route_layout(200e3, TOE, "diverging", "right", "low", 1), "turnout", TOE, "right", "diverging")
    panel = build_field(FieldTask("old", pair, case, y_w, emu.wheel_load, (400.0,)))[400.0]
    plain = contact_field([pair], [0.0], y_w, emu.wheel_load, ["plain"])
    r0 = 0.5 * (pair.wheelset.radius_left + pair.wheelset.radius_right)
    return {"panel": panel, "plain": plain, "layout": case.layout, "emu": emu, "r0": r0}


def _models(st):
    """Every branch of the equations: the three model kinds, the lateral track, yaw dampers with and without
    their series stiffness, blow-off, cubic bump stops, the switch panel and a canted curve's transitions."""
    emu, r0, panel, lay = st["emu"], st["r0"], st["panel"], st["layout"]
    front = emu.bogie_semi_spacing + emu.semi_wheelbase
    at_toe = TOE - 0.5e3 - front
    curve = curve_layout(1500e3, 120.0, 1500.0, 20e3, 30e3, 40e3, 20e3, "low", 2)
    rigid_damper = replace(emu, yaw_damper_stiffness=math.inf, bump_stiffness_cubic=2.0, bump_clearance=30.0)
    return {
        "emu, lateral track, switch panel": DynamicsModel(
            emu, "vehicle", panel, lay, 50 / 3.6e-3, 0.4, radius=r0, x0=at_toe, lateral=LateralTrack()
        ),
        "emu without damper stiffness, cubic stops, curve": DynamicsModel(
            rigid_damper, "vehicle", st["plain"], curve, 160 / 3.6e-3, 0.3, radius=r0, x0=30e3
        ),
        "manchester bogie, switch panel": DynamicsModel(
            MANCHESTER, "bogie", panel, lay, 80 / 3.6e-3, 0.4, radius=r0, x0=TOE - 2e3
        ),
        "free wheelset, curve": DynamicsModel(
            emu, "wheelset", st["plain"], curve, 100 / 3.6e-3, 0.4, radius=r0, x0=45e3
        ),
    }


def _random_states(model, rng, n):
    """States about a running vehicle: displacements of a few mm and mrad, rates ten times that per s, the
    internal states (damper strokes, track) of a few tenths of a mm; the car body at times 35-45 mm off its
    bogies, on its bump stops."""
    rot = np.concatenate([model.rotations, model.rotations])
    size = np.concatenate([np.where(rot, 2e-3, 2.0), np.full(model.n_state - 2 * model.n_dof, 0.3)])
    size[model.n_dof : 2 * model.n_dof] *= 10.0
    S = rng.normal(0.0, 1.0, (n, model.n_state)) * size
    if model.kind == "vehicle":
        S[::2, model.index("y_c")] += rng.choice([-1.0, 1.0], S[::2].shape[0]) * rng.uniform(35.0, 45.0)
    return S


def test_compiled_rhs_is_the_numpy_models(setting):
    """At 40 random states and times of each model, the compiled right-hand side equals the numpy model's.
    Both evaluate the same formulas; the tables' y_w interval fraction is computed in another order, so the
    results agree to rounding, not bitwise: 1e-9 of each rate's own size plus 1e-9 of the largest."""
    rng = np.random.default_rng(7)
    for name, model in _models(setting).items():
        f = compiled_rhs(model)
        for s, t in zip(_random_states(model, rng, 40), rng.uniform(0.0, 1.2, 40), strict=True):
            want = model.rhs(t, s)
            got = np.asarray(f(t, s)).ravel()
            assert np.allclose(got, want, rtol=1e-9, atol=1e-9 * np.abs(want).max()), name


def test_compiled_jacobian_is_finite_and_right(setting):
    """The exact Jacobian (what CVODES's Newton iterations use) at rest, where creepages are zero and some patch
    slots carry no load (the guards of N^(1/3) and |F| at 0), is finite; at a running state it matches central
    differences of the numpy model (steps of 1e-6 of each state's size: truncation and rounding ~1e-7 of the
    largest entry, against tabulated kinks within the step at a few states, hence 1e-5)."""
    model = _models(setting)["emu, lateral track, switch panel"]
    f = compiled_rhs(model)
    s, t = ca.SX.sym("s", model.n_state), ca.SX.sym("t")
    jac = ca.Function("jacobian", [t, s], [ca.jacobian(f(t, s), s)])
    assert np.all(np.isfinite(np.asarray(jac(0.0, np.zeros(model.n_state)))))
    state = _random_states(model, np.random.default_rng(1), 1)[0]
    J = np.asarray(jac(0.4, state))
    fd = np.zeros_like(J)
    for k in range(model.n_state):
        h = 1e-6 * max(1.0, abs(state[k]))
        d = np.zeros(model.n_state)
        d[k] = h
        fd[:, k] = (model.rhs(0.4, state + d) - model.rhs(0.4, state - d)) / (2 * h)
    assert np.max(np.abs(J - fd)) < 1e-5 * np.max(np.abs(fd))


def test_a_cvodes_passage_agrees_with_rk45(setting):
    """0.35 s of the EMU car on the lateral track from 0.5 m before the toe until its flange runs against the
    curved blade (contact angle 1.22 rad, 55 kN), by CVODES on the compiled model at its shipped tolerance
    (CVODES_RTOL 3e-5) and by RK45 on the numpy model at rtol 1e-5, both atol 1e-6: two integrators each holding
    its local error, so they agree to the tolerances' order, not to rounding.  Measured on this run: y_w within
    0.0001 mm, the wheels' peak lateral forces within 0.019 %; asserted 0.01 mm and 0.5 % (the order of the
    accumulated local errors over the flange's kinks, where one integrator may step a kink the other steps
    across)."""
    model = _models(setting)["emu, lateral track, switch panel"]
    a = simulate(model, 0.35, method="CVODES")
    b = simulate(model, 0.35)
    assert np.nanmax(a.table["flange_angle_left"]) > 1.0  # the flange is on the blade
    assert np.max(np.abs(a.table["y_w"] - b.table["y_w"])) < 0.01
    for side in ("left", "right"):
        peak_a = np.max(np.abs(a.table[f"lateral_force_{side}"]), axis=0)
        peak_b = np.max(np.abs(b.table[f"lateral_force_{side}"]), axis=0)
        assert np.allclose(peak_a, peak_b, rtol=5e-3)
    assert a.n_rhs > 0


def test_a_cvodes_passage_off_its_tables_fails_clearly(setting):
    """Irregularities x 200 put the rails tens of mm away: the passage stops with a SolveError saying the
    wheelset left the contact table, not with CVODES's own message or a wrong answer."""
    model = _models(setting)["emu, lateral track, switch panel"]
    far = replace(model, track=route_layout(200e3, TOE, "diverging", "right", "low", 2, scale=200.0))
    with pytest.raises(SolveError, match=r"left the contact table \(y_w = .* tabulated"):
        simulate(far, 0.5, method="CVODES")


def test_compiled_model_refuses_a_vertical_track(setting):
    from rpo.dynamics.vertical import VerticalTrack

    model = _models(setting)["free wheelset, curve"]
    with pytest.raises(ValueError, match="vertical track"):
        compiled_rhs(replace(model, vertical=VerticalTrack()))


def test_a_compiled_field_is_shared_only_with_its_own_model(setting):
    models = _models(setting)
    field = compiled_field(setting["plain"])
    with pytest.raises(ValueError, match="not the model's"):
        compiled_rhs(models["emu, lateral track, switch panel"], field)


def test_a_two_station_field_compiles(setting):
    """A field of two stations has one interval (a lookup in y_w alone); its compiled right-hand side is the
    numpy model's as for any field (1e-9, as above)."""
    from rpo.dynamics.tables import ContactField

    plain = setting["plain"]
    two = ContactField(np.array([20e3, 25e3]), (plain.sections[0], plain.sections[0]))
    model = replace(_models(setting)["free wheelset, curve"], contact=two, x0=18e3)
    f = compiled_rhs(model)
    rng = np.random.default_rng(2)
    for s, t in zip(_random_states(model, rng, 10), rng.uniform(0.0, 0.4, 10), strict=True):
        want = model.rhs(t, s)
        assert np.allclose(np.asarray(f(t, s)).ravel(), want, rtol=1e-9, atol=1e-9 * np.abs(want).max())


def test_an_interpolant_is_the_same_table_whichever_way_its_values_cross(monkeypatch):
    """The table crosses into CasADi as a memoryview, or as a list where the binding refuses one: the same
    interpolant, on a 2-D grid (y, interval) of 3 outputs, at nodes and between them."""
    import casadi as ca

    import rpo.dynamics.compiled as compiled

    rng = np.random.default_rng(1)
    y, k = np.linspace(-2.0, 2.0, 9), np.arange(4.0)
    values = rng.normal(size=(k.size, y.size, 3))  # (interval, y, output): C order, grid reversed
    fast = compiled._interpolant("t", [y, k], values)
    real = ca.interpolant

    def refuse(name, kind, grid, v):
        if isinstance(v, memoryview):
            raise NotImplementedError("Wrong number or type of arguments")
        return real(name, kind, grid, v)

    monkeypatch.setattr(compiled.ca, "interpolant", refuse)
    slow = compiled._interpolant("t", [y, k], values)
    for yy, kk in ((0.5, 2.0), (-1.3, 1.0), (2.0, 3.0)):
        assert np.array_equal(np.asarray(fast([yy, kk])), np.asarray(slow([yy, kk])))
    j = 4  # a node: the values themselves
    assert np.allclose(np.asarray(fast([y[j], 2.0])).ravel(), values[2, j])
