"""Equivalent conicity (rpo.conicity): analytic cases, properties, and the EN 15302 reference Δr tables."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad
from scipy.optimize import brentq
from scipy.special import ellipk

from rpo.conicity import (
    METHODS,
    ConicityError,
    conicity_at,
    default_amplitudes,
    equilibrium,
    equivalent_conicity,
    harmonic,
    klingel,
    max_amplitude,
    regression,
    secant,
)

DATA = Path(__file__).resolve().parent / "data" / "en15302"
FUNCS = {"klingel": klingel, "regression": regression, "harmonic": harmonic, "secant": secant}
WINDOWED = ("regression", "harmonic", "secant")
#: rounding level for results that are exact for the piecewise-linear model (sums of ~500 terms of O(1))
EXACT = 1e-12


def grid(h: float, half: float = 12.0) -> np.ndarray:
    return np.linspace(-half, half, int(round(2 * half / h)) + 1)


# -- cones -----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("t", [0.025, 0.15, 0.4])
@pytest.mark.parametrize("centre", ["equilibrium", "balanced"])
def test_cone_gives_its_conicity_by_every_method(t: float, centre: str) -> None:
    # delta_r = 2 t y is linear, so the piecewise-linear model is exact and only rounding remains
    y = grid(0.1)
    table = equivalent_conicity((y, 2.0 * t * y), centre=centre)
    for m in METHODS:
        assert np.all(np.isfinite(table.method(m))), m
        assert np.max(np.abs(table.method(m) - t)) < EXACT, m


def test_cone_on_an_irregular_grid() -> None:
    # the closed-form cell integrals do not need uniform spacing; still exact for a linear delta_r
    y = np.sort(np.random.default_rng(7).uniform(-12.0, 12.0, 300))
    amp = default_amplitudes()
    for m, f in FUNCS.items():
        assert np.max(np.abs(f(y, 0.3 * y, amp) - 0.15)) < EXACT, m


def test_turning_point_on_a_node_is_exact() -> None:
    # amplitude 6.2 puts both turning points on (rounded) nodes, where C - S cancels; the cell areas are
    # summed from the turning point instead, so the cone stays exact (a C - S difference gave 5e-9)
    y = grid(0.1)
    assert abs(klingel(y, 0.8 * y, [6.2])[0] - 0.4) < EXACT


@pytest.mark.parametrize("offset", [-1.0, 0.7, 2.0])
def test_radius_offset_moves_the_equilibrium_not_the_conicity(offset: float) -> None:
    # a constant radius difference (unequal wheel radii) shifts y0 = -offset / (2 t); for a linear delta_r
    # every method is then exact again (rounding only)
    t, y = 0.1, grid(0.1)
    table = equivalent_conicity((y, 2.0 * t * y + offset))
    assert table.y0 == pytest.approx(-offset / (2.0 * t), abs=EXACT)
    assert table.plateau == (table.y0, table.y0)
    reach = 12.0 - abs(table.y0)  # the shift costs range: the well is symmetric about y0
    for m in METHODS:
        col = table.method(m)
        assert np.array_equal(np.isfinite(col), table.amplitude <= reach + 1e-9), m
        assert np.max(np.abs(col[np.isfinite(col)] - t)) < EXACT, m
        assert max_amplitude(y, 2.0 * t * y + offset, m) == pytest.approx(reach, abs=1e-9), m


# -- a smooth nonlinear delta_r with closed forms ---------------------------------------------------------

T_CUBIC, K_CUBIC = 0.1, 0.002  # delta_r = 2 t y + 4 k y^3, i.e. S = t y^2 + k y^4


def cubic_reference(method: str, a: np.ndarray) -> np.ndarray:
    t, k = T_CUBIC, K_CUBIC
    if method == "klingel":
        # J = 2 int_0^a dy / sqrt((a^2 - y^2)(t + k(a^2 + y^2))) = 2 K(-n) / sqrt(t + k a^2),
        # n = k a^2 / (t + k a^2)
        n = k * a * a / (t + k * a * a)
        return np.pi**2 * (t + k * a * a) / (4.0 * ellipk(-n) ** 2)
    return t + {"harmonic": 1.5, "regression": 1.2, "secant": 2.0}[method] * k * a * a


@pytest.mark.parametrize("method", METHODS)
def test_cubic_delta_r_matches_closed_forms(method: str) -> None:
    # Linear interpolation of delta_r (delta_r'' = 24 k y) overestimates |delta_r| by h^2/12 * 24 k |y|
    # = 2 k h^2 |y| on average over a cell; its regression moment is exactly k h^2, and the other weighted
    # means (harmonic, Klingel) are of the same size (measured 0.96-0.99 k h^2).  So the error bound is
    # 1.1 k h^2 = 2.2e-5 at h = 0.1 mm, halving h must divide it by ~4 (O(h^2)), and the secant, which
    # only reads delta_r at nodes (the amplitudes are on the grid), is exact.
    a = default_amplitudes()
    err = [
        np.max(
            np.abs(
                FUNCS[method](grid(h), 2 * T_CUBIC * grid(h) + 4 * K_CUBIC * grid(h) ** 3, a)
                - cubic_reference(method, a)
            )
        )
        for h in (0.1, 0.05)
    ]
    if method == "secant":
        assert max(err) < EXACT
    else:
        assert err[0] < 1.1 * K_CUBIC * 0.1**2
        assert 3.5 < err[0] / err[1] < 4.5


def asymmetric_reference(t: float, c: float, a: float) -> float:
    """Klingel ``tan_gamma_e`` for ``S(u) = t u^2 + c u^3`` by brentq turning points and smooth quadrature."""

    def S(u: float) -> float:
        return t * u * u + c * u**3

    u1 = brentq(lambda v: S(v) - S(v + 2.0 * a), -2.0 * a, 0.0, xtol=1e-15)
    u2 = u1 + 2.0 * a
    u3 = -t / c - u1 - u2  # third root of S = C; C - S = c (u - u1)(u2 - u)(u - u3)
    m = 0.5 * (u1 + u2)

    # with u = m + a sin(theta), (u - u1)(u2 - u) = a^2 cos^2: the integrand is smooth
    def integrand(th: float) -> float:
        return 1.0 / np.sqrt(c * (m + a * np.sin(th) - u3))

    J, _ = quad(integrand, -np.pi / 2, np.pi / 2, epsabs=0.0, epsrel=1e-13)
    return (np.pi / J) ** 2


def test_asymmetric_nonlinear_delta_r_against_quadrature() -> None:
    # delta_r = 2 t u + 3 c u^2 about y0 = 0.7: an asymmetric potential, so the turning points are not
    # symmetric about y0 and must be paired by equal S.  delta_r'' = 6c is constant, so the interpolant
    # error is a nearly uniform offset (<= h^2/8 * 6c = 3e-5 mm), which moves y0 but hardly the
    # conicity; measured 1.0e-6 at h = 0.1 mm, scaling as h^2.
    t, c, y0 = 0.15, 0.004, 0.7
    a = np.array([1.0, 2.5, 4.0, 5.5, 7.0])
    ref = np.array([asymmetric_reference(t, c, ai) for ai in a])
    err = []
    for h in (0.1, 0.05):
        u = grid(h) - y0
        err.append(np.max(np.abs(klingel(grid(h), 2 * t * u + 3 * c * u * u, a) - ref)))
    assert err[0] < 2e-6
    assert 3.5 < err[0] / err[1] < 4.5
    assert equilibrium(grid(0.1), 2 * t * (grid(0.1) - y0))[0] == pytest.approx(y0, abs=EXACT)


# -- flat zones --------------------------------------------------------------------------------------------


@pytest.mark.filterwarnings("error")  # no division by zero anywhere
def test_plateau_gives_zero_inside_and_the_closed_form_outside() -> None:
    # delta_r = 0 on |y| <= b, a cone of conicity t outside: the wheelset crosses the plateau at constant
    # yaw, so J = 2 b / sqrt(C) + pi / sqrt(t) with C = t (a - b)^2, i.e.
    # tan_gamma_e = pi^2 t / (pi + 2 b / (a - b))^2.  b is a node, so the model is exact (rounding only).
    t, b, y = 0.2, 1.5, grid(0.1)
    dr = 2 * t * np.sign(y) * np.maximum(np.abs(y) - b, 0.0)
    a = default_amplitudes()
    table = equivalent_conicity((y, dr), a)
    assert table.plateau == pytest.approx((-b, b), abs=EXACT)
    inside, outside = a <= b, a > b
    expected = np.pi**2 * t / (np.pi + 2 * b / (a[outside] - b)) ** 2
    assert np.all(table.klingel[inside] == 0.0)
    assert np.max(np.abs(table.klingel[outside] - expected)) < EXACT
    for m in WINDOWED:
        assert np.all(table.method(m)[inside] == 0.0), m
        assert np.all(table.method(m)[outside] > 0.0), m


@pytest.mark.filterwarnings("error")
def test_cylindrical_treads_give_zero() -> None:
    # delta_r = 0 everywhere (noise below zero_tol): no restoring term, tan_gamma_e = 0 wherever the
    # sampled range covers the oscillation, NaN beyond (with a note), never an error or a warning
    y = grid(0.1, half=5.0)
    dr = 1e-6 * np.sin(7.0 * y)
    table = equivalent_conicity((y, dr))
    inside = table.amplitude <= 5.0
    for m in METHODS:
        assert np.all(table.method(m)[inside] == 0.0), m
        assert np.all(np.isnan(table.method(m)[~inside])), m
    assert len(table.notes) == len(METHODS)


def test_noise_below_zero_tol_does_not_split_a_plateau() -> None:
    # contact noise of 1e-6 mm on a plateau would create many sign changes; snapped to 0 it is one plateau
    y = grid(0.1)
    dr = 2 * 0.2 * np.sign(y) * np.maximum(np.abs(y) - 2.0, 0.0) + 1e-6 * np.cos(13.0 * y)
    assert equilibrium(y, dr)[1:] == pytest.approx((-2.0, 2.0), abs=EXACT)
    assert klingel(y, dr, [1.5])[0] == 0.0


# -- the EN 15302 reference delta_r tables -------------------------------------------------------------------


def reference_tables() -> tuple[pd.DataFrame, pd.DataFrame]:
    return pd.read_csv(DATA / "reference_delta_r.csv"), pd.read_csv(DATA / "reference_conicity.csv")


@pytest.mark.parametrize("case", [f"E{k}" for k in range(1, 10)])
def test_reference_delta_r_gives_reference_conicity(case: str) -> None:
    # Requirement: EN 15302 Annex F, |dev| <= min(0.05, 0.5 tan_gamma_e) (the table's own band).
    # Measured: <= 0.0007 for E1-E4, E6-E9 -- the reference is rounded to 0.001 (+-0.0005) and computed by
    # a cubic-spline/trapezoid integration -- so we also assert 0.001; E5 (a jagged 6-decimal Δr from a
    # contact search) differs by up to 0.0062 at small amplitude, where the sub-sample shape of Δr matters
    # and the reference's cubic interpolation of S differs from our linear Δr: asserted <= 0.0075.
    dr_all, ref_all = reference_tables()
    dr, ref = dr_all[dr_all.case == case], ref_all[ref_all.case == case]
    a = ref.amplitude.to_numpy()
    # used in the EN convention as it is: the method is mirror-invariant
    value = klingel(dr.y.to_numpy(), dr.delta_r.to_numpy(), a)
    finite = np.isfinite(value)
    # NaN exactly where a turning point would leave the tabulated range (+-6.8 mm or so)
    limit = max_amplitude(dr.y.to_numpy(), dr.delta_r.to_numpy())
    assert np.array_equal(finite, a <= limit)
    assert finite.sum() >= 42  # every case covers at least 1.0-5.1 mm
    dev = value[finite] - ref.tan_gamma_e.to_numpy()[finite]
    band = np.minimum(0.05, 0.5 * ref.tan_gamma_e.to_numpy()[finite])
    assert np.all(np.abs(dev) <= band + 5e-4)  # + half the rounding of the band itself
    assert np.max(np.abs(dev)) <= (0.0075 if case == "E5" else 0.001)


def test_reference_tables_are_mirror_invariant() -> None:
    # EN 15302 (y toward the right rail, r_R - r_L) and rpo (y_w toward the left rail, r_left - r_right)
    # differ by (y, delta_r) -> (-y, -delta_r); every method must give the same numbers (rounding only)
    dr_all, _ = reference_tables()
    a = default_amplitudes()
    for case in ("E5", "E8", "E9"):  # asymmetric: radius offset, jump through zero, unequal wheels
        d = dr_all[dr_all.case == case]
        y, v = d.y.to_numpy(), d.delta_r.to_numpy()
        for centre in ("equilibrium", "balanced"):
            t1 = equivalent_conicity((y, v), a, centre=centre)
            t2 = equivalent_conicity((-y, -v), a, centre=centre)
            assert t2.y0 == pytest.approx(-t1.y0, abs=EXACT)
            for m in METHODS:
                np.testing.assert_allclose(t2.method(m), t1.method(m), rtol=0, atol=1e-11, err_msg=m)


def test_balanced_centre_brings_harmonic_close_to_klingel_on_asymmetric_cases() -> None:
    # For E5 (920/918 mm wheels) the y0-centred harmonic linearisation misses the Klingel reference by up
    # to 0.18, the balanced one (zero mean of delta_r over the assumed cycle) by at most 0.031 (measured).
    dr_all, ref_all = reference_tables()
    d, ref = dr_all[dr_all.case == "E5"], ref_all[ref_all.case == "E5"]
    a = ref.amplitude.to_numpy()
    dev = {c: harmonic(d.y, d.delta_r, a, centre=c) - ref.tan_gamma_e.to_numpy() for c in ("equilibrium", "balanced")}
    assert np.nanmax(np.abs(dev["equilibrium"])) > 0.15
    assert np.nanmax(np.abs(dev["balanced"])) < 0.035


# -- properties ----------------------------------------------------------------------------------------------


@st.composite
def monotone_delta_r(draw: st.DrawFn) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A random increasing piecewise-linear delta_r through zero on an irregular grid, and its slopes."""
    n = draw(st.integers(6, 40))
    gaps = np.array(draw(st.lists(st.floats(0.05, 1.0), min_size=n - 1, max_size=n - 1)))
    slopes = np.array(draw(st.lists(st.floats(0.01, 2.0), min_size=n - 1, max_size=n - 1)))
    y = np.concatenate(([0.0], np.cumsum(gaps)))
    k = draw(st.integers(1, n - 2))
    y -= y[k] + draw(st.floats(0.0, 0.5)) * gaps[k]  # the zero of delta_r, at least half a gap inside
    d = np.concatenate(([0.0], np.cumsum(slopes * gaps)))
    d -= np.interp(0.0, y, d)
    return y, d, slopes


@settings(max_examples=150, deadline=None)
@given(monotone_delta_r(), st.sampled_from(["equilibrium", "balanced"]))
def test_conicity_lies_between_half_the_extreme_slopes(data: tuple, centre: str) -> None:
    # Sturm-type comparison: if a <= delta_r' <= b everywhere, the kinematic wavelength lies between those
    # of the cones a/2 and b/2, so a/2 <= tan_gamma_e <= b/2 (Klingel); regression and harmonic are
    # positively weighted means of delta_r'/2, so the same bounds hold.  The bounds are exact for the
    # piecewise-linear model; 1e-9 relative covers rounding, except for the harmonic integral when an
    # amplitude falls on a node: its arcsin(y/a) at y/a -> 1 is conditioned like sqrt(eps) ~ 1.5e-8, so
    # 1e-7 there (Hypothesis found such a case below a/2 by more than 1e-9).  Mirroring must not change anything.
    y, d, slopes = data
    # the first amplitude always fits: its window reaches to within 1e-9 (relative) of the nearer end (exactly
    # to it, the zero y0 found one rounding unit off the node decides whether the window fits: Hypothesis
    # found y0 = -1.1e-16 with the window ending on y[0], finite one way and NaN mirrored)
    a = np.linspace(0.5 * (1 - 1e-9) * min(-y[0], y[-1]), 0.5 * (y[-1] - y[0]), 12)
    lo, hi = 0.5 * slopes.min(), 0.5 * slopes.max()
    for m in ("klingel", "regression", "harmonic"):
        kw = {} if m == "klingel" else {"centre": centre}
        v = FUNCS[m](y, d, a, zero_tol=0.0, **kw)
        w = FUNCS[m](-y[::-1], -d[::-1], a, zero_tol=0.0, **kw)
        ok = np.isfinite(v)
        assert np.array_equal(ok, np.isfinite(w)), m
        assert ok[0], m
        tol = 1e-7 if m == "harmonic" else 1e-9
        assert np.all(v[ok] >= lo * (1 - tol)) and np.all(v[ok] <= hi * (1 + tol)), m
        np.testing.assert_allclose(w[ok], v[ok], rtol=1e-9, atol=0, err_msg=m)


# -- ranges, NaN, errors, the table ------------------------------------------------------------------------


def test_amplitudes_beyond_the_samples_are_nan_with_a_reason() -> None:
    y = grid(0.1, half=4.0)
    table = equivalent_conicity((y, 0.3 * y))
    assert np.array_equal(np.isfinite(table.klingel), table.amplitude <= 4.0 + 1e-9)
    assert np.array_equal(np.isfinite(table.secant), table.amplitude <= 4.0 + 1e-9)
    assert len(table.notes) == 4
    assert all("outside" in n or "leaves" in n for n in table.notes)
    assert "largest computable amplitude 4 mm" in table.notes[0]


def test_nan_samples_end_the_usable_range() -> None:
    # contact failures (NaN) at |y_w| > 5 mm: only the finite run around y0 is used
    y = grid(0.1)
    dr = np.where(np.abs(y) > 5.0 + 1e-9, np.nan, 0.3 * y)
    v = klingel(y, dr, [3.0, 4.9, 5.5])
    assert v[:2] == pytest.approx(0.15, abs=EXACT)
    assert np.isnan(v[2])
    assert max_amplitude(y, dr) == pytest.approx(5.0)


def test_flat_delta_r_without_centring_is_an_error() -> None:
    y = grid(0.1)
    with pytest.raises(ConicityError, match="no sign change from negative to positive"):
        klingel(y, 0.3 * y + 10.0, [3.0])  # always positive: no centred position
    with pytest.raises(ConicityError, match="sign convention"):
        klingel(y, -0.3 * y, [3.0])  # wrong sign convention: unstable everywhere


@pytest.mark.parametrize(
    ("args", "match"),
    [
        ((np.arange(5.0), np.arange(4.0), [1.0]), "different lengths"),
        ((np.array([0.0, 1.0, 0.5, 2.0]), np.array([-1.0, 0.0, 1.0, 2.0]), [1.0]), "strictly monotone"),
        ((np.linspace(-1, 1, 5), np.linspace(-1, 1, 5), [0.0]), "finite and > 0"),
    ],
)
def test_bad_input_is_refused(args: tuple, match: str) -> None:
    with pytest.raises(ConicityError, match=match):
        klingel(*args)


def test_table_api() -> None:
    y = grid(0.1)
    dr = 0.3 * y + 0.01 * y**3
    contact_like = SimpleNamespace(y_w=y, delta_r=dr)  # a ContactTable is duck-typed by these two names
    table = equivalent_conicity(contact_like)
    assert table.amplitude.size == 61 and table.amplitude[0] == 1.0 and table.amplitude[-1] == 7.0
    df = table.to_dataframe()
    assert list(df.columns) == ["amplitude", *METHODS]
    assert df.shape == (61, 5)
    with pytest.raises(dataclasses.FrozenInstanceError):
        table.y0 = 1.0  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        table.klingel[0] = 0.0
    i3 = int(np.argmin(np.abs(table.amplitude - 3.0)))
    for m in METHODS:
        assert conicity_at((y, dr), 3.0, m) == pytest.approx(table.method(m)[i3], abs=EXACT)
        assert FUNCS[m](y, dr, [3.0])[0] == pytest.approx(table.method(m)[i3], abs=EXACT)
    assert conicity_at(contact_like) == pytest.approx(table.klingel[i3], abs=EXACT)
    with pytest.raises(ConicityError, match="unknown conicity method"):
        conicity_at((y, dr), 3.0, "uic519")  # type: ignore[arg-type]
    with pytest.raises(ConicityError, match="ContactTable"):
        equivalent_conicity(42)
