"""Vehicle dynamics verification: a railway vehicle over old and designed rails, through a turnout.

Units: mm, rad, N, s and t (``docs/conventions.md``).  See ``docs/dynamics.md``.
"""

from collections.abc import Callable


def bench_cases(pair) -> dict[str, tuple[Callable[[], object], str]]:
    """Timing cases for ``scripts/bench.py``: name -> (function, description).

    Parameters
    ----------
    pair : WheelRailPair
        The wheelset on its rails (the bench passes the flagship LMA / worn CN60).
    """
    import numpy as np

    from rpo.dynamics.model import DynamicsModel
    from rpo.dynamics.simulate import simulate
    from rpo.dynamics.tables import DEFAULT_SPACING
    from rpo.dynamics.turnout import route_layout
    from rpo.dynamics.vehicle import MANCHESTER
    from rpo.dynamics.verify import TrackCase, contact_field_for

    y_w = np.round(np.arange(-120, 121) * 0.1, 10)
    layout = route_layout(200e3, 100e3, "through", "right", "low", 1)
    case = TrackCase(layout, "turnout", 100e3, "right", "through")
    field = contact_field_for(pair, case, y_w, MANCHESTER.wheel_load)
    span = MANCHESTER.bogie_semi_spacing + MANCHESTER.semi_wheelbase
    r0 = pair.wheelset.radius_left

    def passage(kmh: float, method: str) -> Callable[[], object]:
        V = kmh / 3.6e-3
        model = DynamicsModel(MANCHESTER, "vehicle", field, case.layout, V, radius=r0, x0=span + 1.0)
        return lambda: simulate(model, (200e3 - 2 * span - 2.0) / V, method=method)

    out: dict[str, tuple[Callable[[], object], str]] = {
        "dynamics_field_switch_panel": (
            lambda: contact_field_for(pair, case, y_w, MANCHESTER.wheel_load),
            f"contact field of the CN60 1:12 switch panel, through route: {len(field.sections)} stations "
            f"({DEFAULT_SPACING:g} mm apart + the plain rail), 241 y_w each, four patch slots per wheel "
            "(contact_sweep + Hertz + load sharing + matching by body and position)",
        ),
    }
    for kmh in (120, 250):
        out[f"dynamics_passage_{kmh}"] = (
            passage(kmh, "CVODES"),
            f"one 200 m passage of the full vehicle (Manchester, 4 wheelsets, 17 DOF), {kmh} km/h, through "
            "route of the CN60 switch panel, low irregularities, the compiled model under CVODES rtol 3e-5 "
            "(its contact field compiled in the call), outputs every 5 ms (goal < 5 s)",
        )
    out.update(_batch_cases(pair))
    for method in ("RK45", "DOP853", "LSODA", "BDF"):
        out[f"dynamics_passage_120_{method}"] = (
            passage(120, method),
            f"the 120 km/h passage on the numpy model under scipy {method} (rtol 1e-5, atol 1e-6), for the "
            "integrator choice",
        )
    return out


def _batch_cases(pair) -> dict[str, tuple[Callable[[], object], str]]:
    """Five irregularity seeds of the shipped turnout problem's vehicle (EMU car on the lateral track) over
    the diverging route's switch panel, one passage at a time (scipy RK45), integrated together
    (:func:`~rpo.dynamics.simulate.simulate_batch`) and compiled under CVODES one after another; each returns
    its RHS counts for the figures."""
    import numpy as np

    from rpo.dynamics.compiled import compiled_field
    from rpo.dynamics.lateral_track import LateralTrack
    from rpo.dynamics.model import DynamicsModel
    from rpo.dynamics.simulate import simulate, simulate_batch
    from rpo.dynamics.turnout import route_layout
    from rpo.dynamics.vehicle import vehicle_by_name
    from rpo.dynamics.verify import TrackCase, contact_field_for

    emu = vehicle_by_name("emu_crh380a")
    length, toe, V = 60e3, 20e3, 50 / 3.6e-3  # the front wheelset from 6.5 m before the toe to 9 m past the lead curve
    y_w = np.round(np.arange(-120, 201) * 0.1, 10)
    layouts = [route_layout(length, toe, "diverging", "right", "low", seed) for seed in range(1, 6)]
    field = contact_field_for(pair, TrackCase(layouts[0], "turnout", toe, "right", "diverging"), y_w, emu.wheel_load)
    span = emu.bogie_semi_spacing + emu.semi_wheelbase
    r0 = 0.5 * (pair.wheelset.radius_left + pair.wheelset.radius_right)
    models = [
        DynamicsModel(emu, "vehicle", field, lay, V, radius=r0, x0=span + 1.0, lateral=LateralTrack())
        for lay in layouts
    ]
    duration = (length - 2 * span - 2.0) / V

    def one_at_a_time() -> dict:
        return {"figures": {"n_rhs_per_passage": [simulate(m, duration).n_rhs for m in models]}}

    def together() -> dict:
        sims = simulate_batch(models, duration)
        return {"figures": {"n_rhs_per_passage": [s.n_rhs for s in sims]}}

    def compiled() -> dict:
        cf = compiled_field(field)
        sims = [simulate(m, duration, method="CVODES", field=cf) for m in models]
        return {"figures": {"n_rhs_per_passage": [s.n_rhs for s in sims]}}

    what = (
        "5 seeds (low irregularities) of the EMU car on the lateral track, diverging route at 50 km/h, 60 m "
        f"with the toe at 20 m ({duration:.2f} s each: onto the curved blade, through the switch panel and the lead "
        "curve), "
        "old (worn) rails, RK45 rtol 1e-5"
    )
    return {
        "dynamics_batch_diverging_5_one_at_a_time": (one_at_a_time, what + ", one passage after another (simulate)"),
        "dynamics_batch_diverging_5_together": (together, what + ", integrated together (simulate_batch)"),
        "dynamics_batch_diverging_5_cvodes": (
            compiled,
            what.replace("RK45 rtol 1e-5", "the compiled model under CVODES rtol 3e-5")
            + ", one after another, the field compiled once",
        ),
    }
