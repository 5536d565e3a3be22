"""Normal-contact (stress) mechanics: Hertz, Kik-Piotrowski and an exact half-space BEM.

Units: mm, N, MPa.  See ``docs/stress.md`` for the models, their formulas, validity and the
measured Kik-Piotrowski-versus-BEM comparison on S1002 / 60E1.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from rpo.contact.halfspace import HalfSpaceContact, solve_normal
from rpo.contact.hertz import HertzContact, hertz, hertz_validity, wheel_rail_curvatures
from rpo.contact.kik_piotrowski import EPSILON, KPContact, kik_piotrowski
from rpo.contact.materials import DEFAULT_WHEEL_LOAD, STEEL, Material, contact_modulus
from rpo.stress.sweep import (
    MODELS,
    PressureMap,
    StressTable,
    main_contacts,
    pressure_maps,
    share_load,
    stress_sweep,
)

__all__ = [
    "DEFAULT_WHEEL_LOAD",
    "EPSILON",
    "MODELS",
    "STEEL",
    "HalfSpaceContact",
    "HertzContact",
    "KPContact",
    "Material",
    "PressureMap",
    "StressTable",
    "bench_cases",
    "contact_modulus",
    "hertz",
    "hertz_validity",
    "kik_piotrowski",
    "main_contacts",
    "pressure_maps",
    "share_load",
    "solve_normal",
    "stress_sweep",
    "wheel_rail_curvatures",
]


def bench_cases(table) -> dict[str, tuple[Callable[[], object], str]]:
    """Timing cases for ``scripts/bench.py``: name -> (function, description).

    Parameters
    ----------
    table : ContactTable
        A contact sweep (the bench passes S1002 / 60E1, 241 positions).
    """
    from rpo.stress.sweep import _side_contacts

    k0 = int(np.argmin(np.abs(table.y_w)))
    flange = np.flatnonzero(table.gamma_left > 0.8)
    cases: dict[str, tuple[Callable[[], object], str]] = {
        "stress_kp_sweep": (
            lambda: stress_sweep(table, models=("hertz", "kp")),
            f"Hertz + Kik-Piotrowski, whole sweep ({table.y_w.size} positions, 2 wheels)",
        ),
        "stress_pressure_map_bem": (
            lambda: pressure_maps(table, float(table.y_w[k0]), "left"),
            "one position, left wheel: geometry, load split, KP and BEM at 0.2 mm",
        ),
    }
    modulus = contact_modulus()
    for name, k in (("tread", k0), ("flange", int(flange[0]) if flange.size else None)):
        if k is None:
            continue
        res = _side_contacts(table, "left", np.array([k]), DEFAULT_WHEEL_LOAD, ("bem",), 0.2, STEEL, STEEL, True)
        patch = res.bem[0]
        if patch is None:
            continue
        gap = patch.gap
        cases[f"stress_bem_patch_{name}"] = (
            lambda gap=gap: solve_normal(gap, 0.2, 0.2, DEFAULT_WHEEL_LOAD, modulus),
            f"one BEM patch (cold start), 0.2 mm cells, {gap.shape[0]} x {gap.shape[1]}, {name} "
            f"contact at y_w = {table.y_w[k]:.1f} mm",
        )
    return cases
