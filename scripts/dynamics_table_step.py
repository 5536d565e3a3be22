"""Convergence of a dynamics verdict in the contact tables' ``y_w`` step (``dynamics.y_step``).

Runs a dynamics problem (default the flagship ``problems/lma_cn60_turnout.yaml``) at each given table step, without
its station-spacing convergence pair (that is the run's own check), and sets every new/old ratio of every route,
rail and criterion against the finest step's.  Writes ``table_step.csv`` (one row per step, route, rail and
criterion: old, new, ratio, the seeds' ratio range, the ratio's change against the finest step [%]),
``table_step.json`` (per step: the largest change, the criteria the new rails are worse on, wall time, right-hand
sides) and ``table_step.png`` (the changes per criterion against the step) into ``--out``.

Usage::

    python scripts/dynamics_table_step.py --steps 0.1 0.05 0.025 --out results/dynamics_table_step
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from rpo.problem.dynamics import design_rails, load_dynamics  # noqa: E402
from rpo.problem.dynamics_verify import solve_dynamics, verdicts  # noqa: E402
from rpo.problem.schema import DynamicsSpec  # noqa: E402
from rpo.rundir import claim_out, run_directory, write_csv, write_json  # noqa: E402


def ratios(summary: dict, step: float) -> list[dict]:
    """One row per judged route, rail and criterion of a dynamics summary at table step ``step`` [mm]."""
    return [
        {
            "y_step_mm": step,
            "where": where,
            "metric": metric,
            "old": v["old"],
            "new": v["new"],
            "ratio": v["ratio"],
            "ratio_min": v["ratio_range"][0],
            "ratio_max": v["ratio_range"][1],
        }
        for _, metric, where, v, _met in verdicts(summary)
    ]


def figure(table: pd.DataFrame, path: Path) -> None:
    """The change of every ratio against the finest step [%], per criterion, against the table step [mm]."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 5))
    colours = plt.get_cmap("tab10").colors
    styles = ("o-", "s--", "^:", "D-.")  # with ten colours: forty criteria told apart
    for i, ((where, metric), g) in enumerate(table.groupby(["where", "metric"], sort=False)):
        g = g.sort_values("y_step_mm")
        style, c = styles[(i // len(colours)) % len(styles)], colours[i % len(colours)]
        ax.plot(g.y_step_mm, g.change_pct, style, color=c, lw=1, ms=3, label=f"{where}: {metric}")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xscale("log")
    steps = np.sort(table.y_step_mm.unique())
    ax.set_xticks(steps, [f"{s:g}" for s in steps])
    ax.minorticks_off()
    ax.set_xlabel("contact table step in y_w [mm]")
    ax.set_ylabel("new/old ratio against the finest step [%]")
    ax.set_title("Dynamics verdict against the contact tables' y_w step")
    ax.legend(fontsize=5, ncol=2, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=150)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", default=str(ROOT / "problems" / "lma_cn60_turnout.yaml"))
    ap.add_argument("--steps", nargs="+", type=float, default=[0.1, 0.05, 0.025], help="table steps [mm]")
    ap.add_argument("--out", default=str(ROOT / "results" / "dynamics_table_step"))
    a = ap.parse_args()
    path = Path(a.problem)
    lp, spec, _ = load_dynamics(path)
    claim_out(a.out)  # a refused or busy --out is found before the runs, not after them
    steps = sorted(set(a.steps), reverse=True)
    rows, runs = [], {}
    for step in steps:
        print(f"y_step {step:g} mm ...", flush=True)
        t0 = time.perf_counter()
        run = solve_dynamics(
            lp,
            DynamicsSpec.model_validate({**spec.model_dump(), "y_step": step, "convergence": False}),
            progress=lambda _m: None,
            base=path.parent,
            design=design_rails,
        )
        rows += ratios(run.summary, step)
        runs[step] = {
            "wall_time_s": time.perf_counter() - t0,
            "rhs_evaluations": run.summary.get("rhs_evaluations"),
            "worse": run.summary["verdict"]["worse"] if run.summary.get("verdict") else None,
        }
    table = pd.DataFrame(rows)
    finest = table[table.y_step_mm == steps[-1]].set_index(["where", "metric"]).ratio
    keys = list(zip(table["where"], table.metric, strict=True))
    table["change_pct"] = 100.0 * (table.ratio / finest.loc[keys].to_numpy() - 1)
    for step in runs:
        at = table[table.y_step_mm == step]
        i = int(np.nanargmax(np.abs(at.change_pct.to_numpy())))
        runs[step]["largest_change_pct"] = float(at.change_pct.iloc[i])
        runs[step]["largest_change_at"] = f"{at['where'].iloc[i]}: {at.metric.iloc[i]}"
    with run_directory(a.out, command="dynamics_table_step", problem=str(path)) as tmp:
        write_csv(table, tmp / "table_step.csv")
        write_json(tmp / "table_step.json", {"problem": str(path), "finest_mm": steps[-1], "steps": runs})
        figure(table, tmp / "table_step.png")
    for step, r in runs.items():
        print(
            f"  {step:g} mm: largest change {r['largest_change_pct']:+.2f} % ({r['largest_change_at']}), "
            f"{r['wall_time_s']:.0f} s"
        )


if __name__ == "__main__":
    main()
