"""Dynamics verification: wheelset, bogie and vehicle on tabulated contact (rpo.dynamics)."""

from __future__ import annotations

import numpy as np
import pytest

from rpo.contact.pair import WheelRailPair
from rpo.dynamics.creep import creep_forces, kalker_coefficients
from rpo.dynamics.model import DynamicsModel
from rpo.dynamics.simulate import simulate
from rpo.dynamics.tables import ContactField, section_table
from rpo.dynamics.track import TrackLayout, irregularities
from rpo.dynamics.vehicle import MANCHESTER
from rpo.profiles import generators as gen
from rpo.track import Track, Wheelset

R0 = 460.0
GRID = np.round(np.arange(-10.0, 10.0001, 0.1), 6)


def _cone_field(tan_gamma: float) -> ContactField:
    pair = WheelRailPair.symmetric(
        gen.cone(tan_gamma, flange=True), gen.rail_60e1(), Track(), Wheelset(radius_left=R0, radius_right=R0)
    )
    return ContactField(np.array([0.0]), (section_table(pair, GRID, MANCHESTER.wheel_load, "cone"),))


@pytest.fixture(scope="module")
def cone05() -> ContactField:
    return _cone_field(0.05)


def _zero_crossings(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    k = np.nonzero((y[:-1] < 0.0) & (y[1:] >= 0.0))[0]
    return t[k] - y[k] * (t[k + 1] - t[k]) / (y[k + 1] - y[k])


def test_kalker_coefficients_table_values():
    # Kalker's table at nu = 0.25, a/b = 1: C11 = 4.12, C22 = 3.67, C23 = 1.47, C33 = 1.19 (exact nodes)
    c = kalker_coefficients(np.array(5.0), np.array(5.0), nu=0.25)
    assert np.allclose([float(v) for v in c], [4.12, 3.67, 1.47, 1.19], atol=1e-12)


def test_creep_saturation_limits():
    # small creepage: the linear law (saturation factor 1 - beta/3 + ...); large: the friction limit mu N
    N, mu = 80000.0, 0.4
    small = creep_forces(1e-6, 0.0, 0.0, N, 6.0, 5.0, mu, 82000.0)
    c11 = kalker_coefficients(6.0, 5.0)[0]
    assert float(small.fx) == pytest.approx(-82000.0 * 30.0 * c11 * 1e-6, rel=1e-3)
    big = creep_forces(0.05, 0.05, 0.0, N, 6.0, 5.0, mu, 82000.0)
    assert float(np.hypot(big.fx, big.fy)) == pytest.approx(mu * N, rel=1e-12)


def test_free_wheelset_klingel_wavelength(cone05):
    """A free coned wheelset hunts with Klingel's kinematic wavelength 2 pi sqrt(r0 e / tan gamma).

    At 20 m/s the inertia terms shift the wavelength by ~(m omega V / 2 f22)^2 ~ 1e-4; the wheelset roll
    adds r0 dphi/dy_w ~ 3 % to the lateral slip (Klingel neglects it), i.e. -1.5 % on the wavelength,
    partly compensated by the 5 % larger conicity of the cone on the curved 60E1 head: the issue's 1 %
    holds with the cone's tan gamma, and the roll-corrected kinematic wavelength (with the tabulated
    conicity) is met within 0.5 %.
    """
    st = cone05.sections[0]
    c = int(np.argmin(np.abs(GRID)))
    e = 0.5 * (st.patches[3, 0, 0, c] - st.patches[3, 1, 0, c])
    V = 20000.0
    model = DynamicsModel(MANCHESTER, "wheelset", cone05, TrackLayout.tangent(1e6), V, radius=R0)
    s0 = np.zeros(2 * model.n_dof)
    s0[0] = 1.0
    sim = simulate(model, 4 * 16500.0 / V, s0, output_step=0.001, rtol=1e-6, atol=1e-7)
    wavelength = np.diff(_zero_crossings(sim.t, sim.coordinate("y_w"))).mean() * V
    klingel = 2 * np.pi * np.sqrt(R0 * e / 0.05)
    assert wavelength == pytest.approx(klingel, rel=0.01)
    sel = np.abs(GRID) <= 3.0
    lam = np.polyfit(GRID[sel], st.delta_r[sel], 1)[0] / 2
    droll = np.polyfit(GRID[sel], st.roll[sel], 1)[0]
    assert wavelength == pytest.approx(2 * np.pi * np.sqrt(R0 * e * (1 + R0 * droll) / lam), rel=0.005)


def _s1002_field() -> ContactField:
    pair = WheelRailPair.symmetric(gen.s1002(), gen.rail_60e1())
    return ContactField(np.array([0.0]), (section_table(pair, GRID, MANCHESTER.wheel_load, "S1002/60E1"),))


@pytest.fixture(scope="module")
def s1002() -> ContactField:
    return _s1002_field()


def test_symmetric_bogie_mirror_symmetry(s1002):
    """A symmetric bogie on a symmetric track: started centred it stays centred, and the response to -1 mm
    is the mirror image of the response to +1 mm (the tables are odd/even in y_w to ~1e-9 mm)."""
    model = DynamicsModel(MANCHESTER, "bogie", s1002, TrackLayout.tangent(1e6), 120 / 3.6e-3, radius=R0)
    n = model.n_dof
    rest = simulate(model, 0.5, output_step=0.01)
    assert np.max(np.abs(rest.states[:, :n])) < 1e-6  # mm / rad: numerical noise of the tables only
    s0 = np.zeros(2 * n)
    s0[[model.index("y_w", 0), model.index("y_w", 1)]] = 1.0
    plus = simulate(model, 1.0, s0, output_step=0.01, rtol=1e-8, atol=1e-9)
    minus = simulate(model, 1.0, -s0, output_step=0.01, rtol=1e-8, atol=1e-9)
    scale = np.max(np.abs(plus.states[:, :n]))
    assert np.max(np.abs(plus.states[:, :n] + minus.states[:, :n])) < 1e-5 * scale


def test_time_step_convergence(s1002):
    """Outputs converge with the integrator tolerance: rtol 1e-4 and 1e-6 agree to 0.5 % on the largest lateral
    force and to 0.01 mm on y_w over 25 m of irregular track (low-level spectrum)."""
    track = TrackLayout.tangent(40e3, "low", seed=3)
    model = DynamicsModel(MANCHESTER, "bogie", s1002, track, 120 / 3.6e-3, radius=R0, x0=2e3)
    T = 25e3 / model.speed
    coarse = simulate(model, T, rtol=1e-4, atol=1e-5)
    fine = simulate(model, T, rtol=1e-6, atol=1e-7, max_step=0.004)
    f_c = np.max(np.abs(coarse.table["lateral_force_left"]))
    f_f = np.max(np.abs(fine.table["lateral_force_left"]))
    assert f_c == pytest.approx(f_f, rel=5e-3)
    assert np.max(np.abs(coarse.table["y_w"] - fine.table["y_w"])) < 0.01


def test_steady_curve_force_balance(s1002):
    """On the circular arc of a canted curve the lateral contact forces of all wheelsets balance the vehicle's
    cant-deficiency force M (V^2/R - g theta).  Averaged over the last 3.2 s in the arc (two periods of the
    decaying 0.6 Hz car-body sway after the transition, whose inertia forces average out); 1 % tolerance."""
    from rpo.contact.materials import GRAVITY
    from rpo.dynamics.track import curve_layout

    R, cant = 1500e3, 60.0
    layout = curve_layout(R, cant, 1500.0, 40e3, 40e3, 160e3, 0.0)
    V = 120 / 3.6e-3
    model = DynamicsModel(MANCHESTER, "vehicle", s1002, layout, V, radius=R0, x0=12e3)
    lead = MANCHESTER.bogie_semi_spacing + MANCHESTER.semi_wheelbase
    sim = simulate(model, (238e3 - 12e3 - lead) / V, output_step=0.01)  # leading wheelset ends at 238 m
    last = sim.t > sim.t[-1] - 3.2
    total = [model.outputs(t, s)[1].fy.sum() for t, s in zip(sim.t[last], sim.states[last], strict=True)]
    a_nc = V**2 / R - GRAVITY * np.arcsin(cant / 1500.0)
    assert a_nc > 0
    assert np.mean(total) == pytest.approx(MANCHESTER.mass * a_nc, rel=0.01)


def test_linear_critical_speed_of_a_coned_bogie(cone05):
    """Eigenvalue critical speed of the Manchester bogie on a 1:20 cone: a bracketed root (stable below)."""
    from rpo.dynamics.stability import critical_speed, growth_rate

    def make(v):
        return DynamicsModel(MANCHESTER, "bogie", cone05, TrackLayout.tangent(1e7), v, radius=R0)

    vc = critical_speed(make, 50 / 3.6e-3, 600 / 3.6e-3)
    assert 100 / 3.6e-3 < vc < 600 / 3.6e-3
    assert growth_rate(make(0.97 * vc))[0] < 0.0 < growth_rate(make(1.03 * vc))[0]


@pytest.mark.slow
def test_nonlinear_onset_of_hunting_matches_linear_critical_speed(cone05):
    """Bifurcation sweep with decreasing speed (nonlinear tables, saturated creep, 1 mm oscillation): the
    growth rate changes sign within 5 % of the eigenvalue critical speed (measured: 340.1 vs 339.7 km/h)."""
    from rpo.dynamics.stability import critical_speed, hunting_sweep

    def make(v):
        return DynamicsModel(MANCHESTER, "bogie", cone05, TrackLayout.tangent(1e8), v, radius=R0)

    vc = critical_speed(make, 50 / 3.6e-3, 600 / 3.6e-3)
    sweep = hunting_sweep(make, vc * np.arange(1.06, 0.92, -0.02), 1.5, amplitude=1.0)
    assert np.isfinite(sweep.onset)
    assert sweep.onset == pytest.approx(vc, rel=0.05)


def test_irregularity_interpolation_is_smooth_and_exact_at_samples():
    """The quintic Hermite interpolant reproduces the sampled alignment/cross level and their slopes, and its
    derivative output is the derivative of its value output (checked by central differences)."""
    track = TrackLayout.tangent(50e3, "high", seed=7)
    xs = track.irregularity_x[5:400:7]
    st = track.at(xs)
    assert np.allclose(st.alignment, track.irregularity[0, 0, 5:400:7], atol=1e-9)
    assert np.allclose(st.dcross_level, track.irregularity[1, 1, 5:400:7], atol=1e-12)
    x = np.linspace(1e3, 40e3, 777)
    h = 1e-3
    fd = (track.at(x + h).alignment - track.at(x - h).alignment) / (2 * h)
    assert np.allclose(track.at(x).dalignment, fd, atol=1e-7)
    assert np.max(np.abs(track.at(x).alignment)) > 1.0  # a high-level realisation has mm amplitudes


def test_irregularities_are_their_sum_of_cosines():
    """The samples (from seed-free cos/sin matrices and the angle-sum identity) are the spectrum's sum of
    cosines with the seed's phases, and their derivatives its derivatives: 1e-12 of the amplitude (the two
    sums round differently over 2000 harmonics, ~1e-15 each)."""
    from rpo.dynamics.track import _HALF_GAUGE_M, _HARMONICS, _LAMBDA, _SPECTRA, _WC, _WR, _WS

    x, values = irregularities(30e3, "low", 5)
    W = np.linspace(2 * np.pi / _LAMBDA[1], 2 * np.pi / _LAMBDA[0], _HARMONICS)
    phases = np.random.default_rng(5).uniform(0.0, 2 * np.pi, (2, W.size))
    amp = 1e3 * np.sqrt(2.0 * _SPECTRA["low"][0] * _WC**2 / ((W**2 + _WR**2) * (W**2 + _WC**2)) * (W[1] - W[0]))
    arg = x[:, None] * W * 1e-3 + phases[0]
    scale = np.max(np.abs(values[0, 0]))
    k = W * 1e-3
    assert np.allclose(values[0, 0], np.cos(arg) @ amp, rtol=0, atol=1e-12 * scale)
    assert np.allclose(values[0, 1], -np.sin(arg) @ (amp * k), rtol=0, atol=1e-12 * scale * k[-1])
    assert np.allclose(values[0, 2], -np.cos(arg) @ (amp * k * k), rtol=0, atol=1e-12 * scale * k[-1] ** 2)
    # cross level: its own spectrum and phases
    Sc = (_SPECTRA["low"][1] / _HALF_GAUGE_M**2) * _WC**2 * W**2 / ((W**2 + _WR**2) * (W**2 + _WC**2) * (W**2 + _WS**2))
    amp_c = np.sqrt(2.0 * Sc * (W[1] - W[0]))
    arg_c = x[:, None] * k + phases[1]
    scale_c = np.max(np.abs(values[1, 0]))
    assert np.allclose(values[1, 0], np.cos(arg_c) @ amp_c, rtol=0, atol=1e-12 * scale_c)
    assert np.allclose(values[1, 2], -np.cos(arg_c) @ (amp_c * k * k), rtol=0, atol=1e-12 * scale_c * k[-1] ** 2)
