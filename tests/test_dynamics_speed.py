"""Batched passages (rpo.dynamics.model.stack_models, rpo.dynamics.simulate.simulate_batch): the same answers
as one passage at a time, from one right-hand-side call for all of them."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from rpo.dynamics.lateral_track import LateralTrack
from rpo.dynamics.model import DynamicsModel, stack_models
from rpo.dynamics.simulate import simulate, simulate_batch
from rpo.dynamics.turnout import route_layout
from rpo.dynamics.vehicle import vehicle_by_name
from rpo.dynamics.verify import FieldTask, TrackCase, build_field

TOE = 100e3


@pytest.fixture(scope="module")
def diverging():
    """The worn CN60 switch panel's diverging route at two station spacings (y_w every 0.5 mm), and the
    EMU car on the lateral track at the route's 50 km/h over two irregularity seeds, its leading wheelset
    0.5 m before the toe."""
    from rpo.problem import load_problem

    pair = load_problem(Path(__file__).resolve().parents[1] / "problems" / "lma_cn60_worn.yaml").pair()
    vehicle = vehicle_by_name("emu_crh380a")
    y_w = np.round(np.arange(-24, 41) * 0.5, 10)
    case = TrackCase(route_layout(200e3, TOE, "diverging", "right"), "turnout", TOE, "right", "diverging")
    fields = build_field(FieldTask("old", pair, case, y_w, vehicle.wheel_load, (400.0, 200.0)))
    layouts = [route_layout(200e3, TOE, "diverging", "right", "low", seed) for seed in (1, 2)]
    r0 = 0.5 * (pair.wheelset.radius_left + pair.wheelset.radius_right)
    front = vehicle.bogie_semi_spacing + vehicle.semi_wheelbase

    def model(field, layout):
        return DynamicsModel(
            vehicle,
            "vehicle",
            field,
            layout,
            50 / 3.6e-3,
            0.4,
            radius=r0,
            x0=TOE - 0.5e3 - front,
            lateral=LateralTrack(),
        )

    # members: seed 1 and 2 at 400 mm, seed 1 at 200 mm (fields with different stations, one y_w grid)
    return [model(fields[400.0], layouts[0]), model(fields[400.0], layouts[1]), model(fields[200.0], layouts[0])]


def test_stacked_rhs_is_each_members_rhs(diverging):
    """At random states and times (wheelsets up to +-4 mm, around the toe), column j of the stacked model's
    right-hand side is member j's own.  The operations per column are the same floating-point operations;
    only the order of the four patches' sums may differ, hence 1e-12 relative, not 0."""
    stack = stack_models(diverging)
    m0 = diverging[0]
    rng = np.random.default_rng(3)
    rot = np.concatenate([m0.rotations, m0.rotations])
    size = np.concatenate([np.where(rot, 2e-3, 2.0), np.full(m0.n_state - 2 * m0.n_dof, 0.3)])
    size[m0.n_dof : 2 * m0.n_dof] *= 10.0  # rates: mm/s and rad/s
    for _ in range(5):
        S = rng.normal(0.0, 1.0, (m0.n_state, len(diverging))) * size[:, None]
        t = rng.uniform(0.0, 0.6, len(diverging))
        batched = stack.rhs(t, S)
        for j, m in enumerate(diverging):
            alone = m.rhs(float(t[j]), S[:, j])
            assert np.allclose(batched[:, j], alone, rtol=1e-12, atol=1e-12 * np.abs(alone).max())


def test_batched_passages_take_the_steps_of_one_at_a_time(diverging):
    """0.08 s of each member (the leading wheelset from 0.5 m before the toe onto the blade) integrated
    together and alone: the same right-hand-side evaluations (the same steps, accepted and rejected) and
    states equal to rounding (the step control compares the same numbers; 1e-9 mm / rad / per s allows a
    few ulps carried through the few hundred steps); the histories equal the model's outputs at the same
    instants."""
    duration = 0.08
    together = simulate_batch(diverging, duration)
    for m, sim in zip(diverging, together, strict=True):
        alone = simulate(m, duration)
        assert sim.n_rhs == alone.n_rhs
        assert np.max(np.abs(sim.states - alone.states)) < 1e-9
        for name in ("lateral_force_left", "flange_angle_right", "acc_lat_carbody", "y_w"):
            assert np.allclose(sim.table[name], alone.table[name], rtol=1e-9, atol=1e-9, equal_nan=True)
    # the vectorised histories: the outputs of the model at a few instants, one at a time
    sim = together[0]
    for j in (0, 7, 16):
        _, res = sim.model.outputs(sim.t[j], sim.states[j])
        assert np.allclose(sim.table["lateral_force_left"][j], res.lateral[0], rtol=1e-12)
        assert np.allclose(sim.table["wear_index_right_1"][j], res.patch_wear[1, 1], rtol=1e-12)


def test_stack_models_refuses_different_vehicles_or_speeds(diverging):
    with pytest.raises(ValueError, match="speed"):
        stack_models([diverging[0], replace(diverging[1], speed=2.0 * diverging[1].speed)])


def test_a_batched_passage_off_its_tables_is_named(diverging):
    """A member whose track is far out of line (irregularities x 200: the rails tens of mm away)
    fails the batch with a SolveError that names that member."""
    from rpo.errors import SolveError

    far = replace(diverging[1], track=route_layout(200e3, TOE, "diverging", "right", "low", 2, scale=200.0))
    with pytest.raises(SolveError, match="second.*left the contact table"):
        simulate_batch([diverging[0], far], 0.01, names=["first", "second"])


@pytest.mark.slow
def test_batched_metrics_agree_with_one_at_a_time_over_the_blade(diverging):
    """1.2 s (17 m) of each member onto and along the curved blade, integrated together and alone.  Over
    thousands of steps the last-digit differences of the batched arithmetic (summation order) can flip an
    accept/reject decision, after which the two runs take different steps: they then agree to the
    integrator's accuracy, not to rounding.  The peak lateral force and mean wear number of every wheel,
    and the largest y_w, agree within 0.1 % of the passage's largest value (the local tolerance is rtol 1e-5 of
    the states, so an error scales with the passage's forces, not with a lightly loaded wheel's own peak; the
    flange peaks, sampled every 5 ms from the dense output, are where the step sequence shows most: measured
    0.12 % of a rear wheel's own 2.5 kN peak, 0.015 % of the 20 kN largest)."""
    duration = 1.2
    together = simulate_batch(diverging, duration)
    for m, sim in zip(diverging, together, strict=True):
        alone = simulate(m, duration)
        assert abs(sim.n_rhs / alone.n_rhs - 1.0) < 0.01  # the same steps but for a few
        for side in ("left", "right"):
            for name, reduce in (("lateral_force", np.max), ("wear_index", np.mean)):
                a = reduce(np.abs(sim.table[f"{name}_{side}"]), axis=0)
                b = reduce(np.abs(alone.table[f"{name}_{side}"]), axis=0)
                assert np.allclose(a, b, rtol=1e-3, atol=1e-3 * np.max(b))
        assert np.max(np.abs(sim.table["y_w"])) == pytest.approx(np.max(np.abs(alone.table["y_w"])), rel=1e-3)


def test_a_batch_tells_its_progress_as_it_advances(diverging):
    """simulate_batch calls ``progress`` with the slowest member's completed fraction: increasing, ending at 1,
    once a percent of the duration has passed since the last call (what rpo dynamics turns into the workers'
    ticks).  A gap is at most that percent plus one step (RK45's steps here are below 0.6 ms, its stability
    limit with the lateral track: 1.2 % of 0.05 s), so below 3 %."""
    told = []
    simulate_batch(diverging[:2], 0.05, progress=told.append)
    assert told[-1] == 1.0 and all(b > a for a, b in zip(told, told[1:], strict=False))
    assert len(told) >= 30 and np.max(np.diff([0.0, *told])) < 0.03


@pytest.mark.parametrize("integrator", ["rk45", "cvodes"])
def test_run_passages_ticks_a_hundred_a_passage(diverging, integrator):
    """run_passages tells PASSAGE_TICKS per passage in all, in increments (the parent's percent display): the
    batched RK45 every percent of the simulated time, CVODES after each of its intervals (1 s: once here)."""
    from rpo.dynamics.verify import PASSAGE_TICKS, Passage, run_passages

    m = diverging[0]
    # 23.5 m of straight track: the 20 m car from 1 m in, 0.11 s (the field's switch panel lies beyond it)
    case = TrackCase(route_layout(23.5e3, 2e3, "through", "right", "low", 1), "turnout", 2e3, "right", "through")
    p = Passage("old", 1, m.vehicle, "vehicle", case, m.speed, 0.4, m.radius, 0.005, LateralTrack(), None, integrator)
    ticks = []
    run_passages((p, replace(p, seed=2)), (m.contact, m.contact), ticks.append)
    assert sum(ticks) == 2 * PASSAGE_TICKS and len(ticks) >= (10 if integrator == "rk45" else 2)
    assert all(t > 0 for t in ticks)
