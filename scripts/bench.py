"""Benchmarks of rpo: wall times of the hot paths, written to results/bench.json (and printed).

Run: ``python scripts/bench.py [--repeat N] [--out results/bench.json]``.  Threads are pinned to one
core (OMP/MKL/OpenBLAS = 1) so the figures are single-core figures.  Each case reports the best and
the median of ``repeat`` runs, after one warm-up run (which builds caches, e.g. CasADi functions).
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import atexit  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import shutil  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402


def timed(fn: Callable[[], object], repeat: int, warm_up: bool = True) -> dict:
    """Best and median wall time of ``fn`` over ``repeat`` runs after one warm-up [s]; a case returning
    ``{"figures": {...}}`` adds those figures (e.g. RHS counts) of its last run."""
    if warm_up:
        fn()
    times = []
    extra: dict = {}
    for _ in range(repeat):
        t0 = time.perf_counter()
        r = fn()
        times.append(time.perf_counter() - t0)
        if isinstance(r, dict) and "figures" in r:
            extra = r["figures"]
    return {"best_s": min(times), "median_s": statistics.median(times), "repeat": repeat, **extra}


def cases() -> dict[str, tuple[Callable[[], object], str]]:
    """The benchmark cases: name -> (function, description)."""
    from rpo.conicity import equivalent_conicity
    from rpo.contact import WheelRailPair, contact_sweep, default_y_w
    from rpo.problem import load_problem
    from rpo.problem.run import solve
    from rpo.profiles.generators import builtin_profile
    from rpo.stress import bench_cases as stress_cases

    wheel = builtin_profile("S1002").resample(0.05)
    rail = builtin_profile("60E1").resample(0.05)
    pair = WheelRailPair.symmetric(wheel, rail)
    y_w = default_y_w()
    table = contact_sweep(pair, y_w)
    out = {
        "contact_sweep_s1002_60e1": (
            lambda: contact_sweep(pair, y_w),
            "forward contact, S1002/60E1 1:40, 241 positions, profiles at 0.05 mm",
        ),
        "conicity_s1002_60e1": (
            lambda: equivalent_conicity(table),
            "EN 15302 conicity, 4 methods, amplitudes 1-7 mm step 0.1, from the 241-point ΔR",
        ),
    }
    out.update(stress_cases(table))
    from rpo.contact.loaded import loaded_contact_sweep

    lma_cn60 = contact_sweep(WheelRailPair.symmetric(builtin_profile("LMA"), builtin_profile("CN60")), y_w)
    out["loaded_contact_kp_s1002_60e1"] = (
        lambda: loaded_contact_sweep(table, 83356.5),
        "loaded contact, Kik-Piotrowski, rigid-wheelset equilibrium, S1002/60E1, 241 positions, 83.4 kN (goal < 1 s)",
    )
    out["loaded_contact_kp_lma_cn60"] = (
        lambda: loaded_contact_sweep(lma_cn60, 10000.0),
        "loaded contact, Kik-Piotrowski, rigid-wheelset equilibrium, LMA/CN60, 241 positions, 10 kN (goal < 1 s)",
    )
    flagship = load_problem(Path(__file__).resolve().parents[1] / "problems" / "lma_cn60_worn.yaml")
    out["design_flagship"] = (
        lambda: solve(flagship, progress=lambda _msg: None),
        "rpo design lma_cn60_worn without file output: forward contact on the worn rails, "
        "DAE design (IDAS), splice, verification sweep (241 positions), KP load compensation (a second "
        "trace + verification) and the loaded KP check at 10 and 83.4 kN",
    )
    out["design_flagship_with_files"] = (
        lambda: _design_into_tmp(flagship),
        "the same, plus the stress verification (Hertz + Kik-Piotrowski, original and designed rails) and "
        "every file and figure of the run folder (in-process, warm caches)",
    )
    out["design_flagship_process"] = (
        lambda: subprocess.run(
            [sys.executable, "-m", "rpo.cli", "design", str(flagship.path), "--out", str(_TMP / "process")],
            check=True,
            capture_output=True,
        ),
        "`rpo design problems/lma_cn60_worn.yaml` as a user runs it: a new process (imports, CasADi "
        "functions built) end to end",
    )
    out.update(_grind_cases(flagship))
    out.update(_optimize_cases(flagship))
    out.update(_population_cases(flagship))
    from rpo.dynamics import bench_cases as dynamics_cases

    out.update(dynamics_cases(flagship.pair()))
    turnout = flagship.path.parent / "lma_cn60_turnout.yaml"
    out["dynamics_flagship_process"] = (
        lambda: subprocess.run(
            [sys.executable, "-m", "rpo.cli", "dynamics", str(turnout), "--out", str(_TMP / "dynamics")],
            check=False,  # exit 3 when the new rails are worse on a criterion: the run is complete all the same
            capture_output=True,
        ),
        "`rpo dynamics problems/lma_cn60_turnout.yaml` as a user runs it (new process, the rails designed by a "
        "worker task, both routes, both rails, 5 seeds, the half-spacing pair, critical speeds; 2 workers; "
        "goal < 60 s on 2 cores)",
    )
    from rpo.problem.life import bench_cases as life_cases

    out.update(life_cases(Path(__file__).resolve().parents[1] / "problems" / "lma_cn60_life.yaml"))
    return out


def _grind_cases(flagship) -> dict[str, tuple[Callable[[], object], str]]:
    """The grinding plan of the flagship's designed rails and the as-ground verification (rpo grind without
    the design and the BEM check); the design itself runs once, in the warm-up call."""
    import numpy as np

    from rpo.problem.grind import as_ground_rail, bem_check, choose_plans, grinder_of, verify_rails
    from rpo.problem.run import solve

    designed: dict = {}

    def plan_and_verify() -> object:
        if not designed:
            designed["run"] = solve(flagship, progress=lambda _msg: None, loaded=False)
        run, pair = designed["run"], flagship.pair()
        rails = {s: run.design.rails[s].profile for s in ("left", "right")}
        grinder = grinder_of(flagship.problem.grinding.plan, flagship.base)
        plans, _, known = choose_plans(flagship, grinder, rails, pair, run.verification.table, run.delta_r_target)
        ground = pair.with_rails(*(as_ground_rail(plans[s], pair.rail(s), s) for s in ("left", "right")))
        inside = np.abs(run.verification.table.y_w) <= flagship.problem.design.y_end + 1e-9
        _, table, loaded = verify_rails(
            ground, run.verification.table.y_w[inside], run.delta_r_target[inside], flagship, known
        )
        designed_pair = pair.with_rails(rails["left"], rails["right"])
        return bem_check(flagship, plans, table, loaded[float(flagship.problem.verify.load)], ground, designed_pair)

    return {
        "grind_flagship_plan_and_verify": (
            plan_and_verify,
            "rpo grind lma_cn60_worn after the design: both rails planned for production_96 (MILP set cover, "
            "the contact band's polygon, the plan of the two nearer the goals kept, passes), the as-ground rails "
            "verified rigid and loaded (KP, 10 and 83.4 kN) and by the BEM check at the facet edges (as-ground "
            "0.1 mm cells and conformity, designed 0.2 mm); goal < 10 s",
        )
    }


def _optimize_cases(flagship) -> dict[str, tuple[Callable[[], object], str]]:
    """The design NLP of the flagship: one constraint Jacobian (IDAS forward sensitivities) and one solve."""

    from rpo.optimize.objectives import TERMS
    from rpo.problem import load_problem
    from rpo.problem.optimize import problem_nlp, settings_of
    from rpo.problem.run import solve
    from rpo.problem.sweep import goal_epsilon, peak_pressure, sweep_points, verify_optimum

    built = problem_nlp(flagship)
    nlp = built.nlp
    point_nlp = problem_nlp(flagship, settings_of(flagship, max_iter=flagship.problem.optimize.pareto.max_iter)).nlp
    # a goal-constrained point, as rpo pareto runs it (the bound from the problem's own design)
    own = solve(flagship, progress=lambda *_: None).summary["rrd_error_pct"]
    point = sweep_points(flagship, goal_epsilon(flagship, own))[12]
    # the worn rails' BEM peak is found once per run (rpo pareto hands it to its workers), not per point
    worn = peak_pressure(built.original, flagship.problem.verify.load, flagship.problem.design.y_end)
    # the start rpo optimize used to fail from: the band centre moved from 8.5 to 4 mm
    text = flagship.path.read_text().replace("../rpo/data", str(flagship.path.parent.parent / "rpo" / "data"))
    centre4 = _TMP / "lma_cn60_worn_centre4.yaml"
    centre4.write_text(text.replace("    centre: 8.5\n", "    centre: 4.0\n"))
    nlp4 = problem_nlp(load_problem(centre4)).nlp
    x = nlp.x_start()
    pv = np.concatenate([nlp.weights_vector(nlp.settings.weights), np.full(len(TERMS), 1e6)])
    # Ipopt's own constraint Jacobian, each call at a new point (the trace's Jacobian is cached per point)
    jac_g = nlp.solver.get_function("nlp_jac_g")
    moved = iter(range(1, 10**6))

    def jac() -> object:
        xk = x.copy()
        xk[: nlp.n_w] += 1e-6 * next(moved)
        return jac_g(xk, pv)

    return {
        "optimize_build_flagship": (
            lambda: problem_nlp(flagship),
            "design NLP of lma_cn60_worn built (forward contact, KP scale, start trace, CasADi graph, Ipopt)",
        ),
        "optimize_jacobian_flagship": (
            jac,
            f"one constraint Jacobian of the flagship NLP as Ipopt evaluates it (nlp_jac_g: {nlp.n_w} design "
            "variables with IDAS forward sensitivities on both branches, idas_tol from the problem; f_rrd's "
            "epigraph variables)",
        ),
        "optimize_screen_flagship": (
            lambda: nlp.screen(pv, nlp.settings.screening),
            f"the screening stage of the flagship NLP: {nlp.settings.screening} scrambled Sobol candidates of the "
            "band parameters, objective and constraints without derivatives (one IDAS trace per branch each)",
        ),
        "optimize_nlp_flagship": (
            lambda: nlp.solve(),
            f"one rpo optimize NLP of the flagship from the shipped start: screening, then Ipopt with the "
            f"Gauss-Newton Hessian (max_iter {nlp.settings.max_iter}; the trace's IDAS Jacobian shared by grad_f, "
            "jac_g and the Hessian)",
        ),
        "optimize_nlp_flagship_centre4": (
            lambda: nlp4.solve(),
            "the same from the flagship with band centre 4 mm (a start a plain Ipopt run failed from)",
        ),
        "pareto_point_flagship": (
            lambda: verify_optimum(flagship, point_nlp.solve(point.weights, point.epsilon), worn),
            f"one rpo pareto point of the flagship: Ipopt from the start ({point_nlp.settings.max_iter} iterations "
            f"at most, goal-constrained, weights {point.id}) and its independent verification (design, forward "
            "contact, loaded KP, KP p_max, BEM p_max search)",
        ),
        "pareto_peak_pressure_worn": (
            lambda: peak_pressure(built.original, flagship.problem.verify.load, flagship.problem.design.y_end),
            "KP p_max over the worn flagship's design range and the BEM p_max search (descending KP order, "
            "ratio bound, half-grid check)",
        ),
    }


_TMP = Path(tempfile.mkdtemp(prefix="rpo-bench-"))
atexit.register(shutil.rmtree, _TMP, ignore_errors=True)


def _population_cases(flagship) -> dict[str, tuple[Callable[[], object], str]]:
    """The population verification of a 10-wheel fleet on the flagship's worn and designed rails."""
    import functools

    import yaml

    from rpo.problem import load_problem
    from rpo.problem.population_run import verify_population, write_population
    from rpo.problem.run import solve

    @functools.cache
    def prepared():
        data = yaml.safe_load(flagship.path.read_text())
        data["rail"] = {s: str(flagship.base / v) for s, v in data["rail"].items()}
        fleet = [{"name": "new", "weight": 0.2}]
        fleet += [
            {"name": f"h{d:g}", "generated": {"hollow": float(d)}, "weight": 0.1} for d in np.linspace(0.25, 2.0, 8)
        ]
        fleet += [{"name": "h1_fl2", "generated": {"hollow": 1.0, "flange_thinning": 2.0}, "weight": 0.1}]
        data["wheels"] = {"nominal": "new", "line_speed": 250, "fleet": fleet}
        path = _TMP / "fleet10.yaml"
        path.write_text(yaml.safe_dump(data, sort_keys=False))
        lp = load_problem(path)
        return lp, solve(lp, progress=lambda _msg: None, loaded=False)

    def verify_and_write() -> None:
        lp, run = prepared()
        folder = Path(tempfile.mkdtemp(dir=_TMP))
        write_population(verify_population(lp, run, progress=lambda _msg: None), folder)

    return {
        "population_flagship_10_wheels": (
            verify_and_write,
            "what a wheels: block of 10 wheels adds to rpo design lma_cn60_worn: every wheel on the worn and "
            "the designed rails (rigid sweep over +-12 mm, conicity 1-6 mm, band, jumps, Hertz p_max), "
            "population.csv, wheels/<name>.csv and the three figures (goal < 3 s)",
        )
    }


def _design_into_tmp(flagship) -> None:
    from rpo.problem.run import run_design

    run_design(flagship, _TMP / "in_process", progress=lambda _msg: None)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--repeat", type=int, default=20)
    p.add_argument("--out", default="results/bench.json")
    p.add_argument("--only", help="comma-separated case names (default: all)")
    a = p.parse_args()
    import casadi

    figures = {}
    only = set(a.only.split(",")) if a.only else None
    for name, (fn, what) in cases().items():
        if only is not None and name not in only:
            continue
        # the end-to-end cases take seconds each: a few repeats tell their spread
        if name.startswith(("optimize_nlp", "pareto_point")):
            r = timed(fn, 1)  # one Ipopt solve takes tens of seconds
        elif name.startswith("dynamics_batch_"):
            r = timed(fn, 1, warm_up=False)  # minutes each; nothing to warm up (numpy only)
        else:
            r = timed(
                fn, min(a.repeat, 3) if name.startswith(("design_flagship_", "dynamics_", "optimize_")) else a.repeat
            )
        figures[name] = {"what": what, **r}
        print(f"{name:40s} best {r['best_s'] * 1e3:9.2f} ms   median {r['median_s'] * 1e3:9.2f} ms   ({what})")
    doc = {
        "machine": {
            "python": platform.python_version(),
            "processor": platform.processor() or platform.machine(),
            "numpy": np.__version__,
            "casadi": casadi.__version__,
            "threads": 1,
        },
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
        "figures": figures,
    }
    out = Path(a.out)
    if only is not None and out.exists():  # a partial run updates its cases, keeps the others
        doc["figures"] = {**json.loads(out.read_text()).get("figures", {}), **figures}
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(doc, indent=2) + "\n")
    os.replace(tmp, out)
    print(f"-> {out}")


if __name__ == "__main__":
    main()
