"""``rpo pareto``: the Pareto front of grinding designs (weighted sum + ε-constraint), every point verified."""

from __future__ import annotations

import argparse
from pathlib import Path

from rpo.cli.options import CliError, ProgressBar

#: the address schemes a Dask scheduler listens on
SCHEMES = ("tcp", "tls", "ws", "wss", "ucx")


def parse_scheduler(text: str) -> str:
    """``[SCHEME://]HOST:PORT`` of a Dask scheduler -> the address with its scheme (``tcp://`` when none).

    Raises
    ------
    CliError
        Naming ``--scheduler``: an unknown scheme, no host, no port or a port outside 1-65535.
    """
    scheme, sep, rest = text.strip().partition("://")
    if not sep:
        scheme, rest = "tcp", text.strip()
    host, colon, port = rest.rpartition(":")
    example = "e.g. --scheduler tcp://localhost:8786"
    if scheme not in SCHEMES:
        raise CliError(f"--scheduler {text!r}: unknown scheme {scheme!r}; expected {', '.join(SCHEMES)} ({example})")
    if not colon or not host.strip("[]") or not port.isdigit():
        raise CliError(f"--scheduler {text!r}: expected [SCHEME://]HOST:PORT ({example})")
    if not 1 <= int(port) <= 65535:
        raise CliError(f"--scheduler {text!r}: port {port} is outside 1-65535 ({example})")
    return f"{scheme}://{host}:{int(port)}"


def keep_partial(lost, lp, out: Path) -> None:
    """Publish the points a lost cluster (:class:`rpo.problem.workers.ClusterLost`) had finished into ``out``.

    ``pareto_partial.csv`` holds their rows (no front is built from part of a sweep) and summary.json says
    ``"complete": false``; the error's message then names the file.
    """
    import pandas as pd

    from rpo.rundir import run_directory, versions, write_json

    with run_directory(out, command="pareto", problem=str(lp.path), complete=False) as tmp:
        rows = [{k: v for k, v in row.items() if k != "chosen"} for row, _ in lost.rows]  # no design objects
        pd.DataFrame(rows).to_csv(tmp / "pareto_partial.csv", index=False)
        write_json(
            tmp / "summary.json",
            {"complete": False, "why": str(lost), "points_done": len(lost.rows), "versions": versions()},
        )
    lost.tell(f"{lost}; the points finished so far are kept in {out / 'pareto_partial.csv'} (the sweep did not end)")


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``rpo pareto`` to the sub-command parsers."""
    c = sub.add_parser("pareto", help="Pareto front of grinding designs (weighted sum + ε-constraint), verified")
    c.add_argument("problem", help="YAML design problem (optimize.pareto sets the sweep)")
    c.add_argument("--out", help="output folder (default results/<problem name>_pareto)")
    c.add_argument("--workers", type=int, help="local worker processes (default optimize.pareto.workers)")
    c.add_argument("--scheduler", help="address of an existing Dask scheduler, e.g. tcp://host:8786")
    c.add_argument(
        "--design-ranges",
        help="design ranges |y_w| <= Y swept as a decision, comma-separated [mm] (overrides "
        "optimize.pareto.design_ranges), e.g. 8,9,10,11,12",
    )
    c.add_argument(
        "--load-factors",
        help="load compensation factors swept with every design range besides the problem's own, comma-separated "
        "(overrides optimize.pareto.load_factors), e.g. 0.3",
    )
    c.add_argument(
        "--knee-rrd-error-loaded-pct",
        type=float,
        help="largest RRD error at verify.load the knee may have by the half-space BEM [%%] (overrides "
        "optimize.pareto.knee_rrd_error_loaded_pct), e.g. 2",
    )
    c.add_argument("--divisions", type=int, help="simplex divisions per design range (optimize.pareto.divisions)")
    c.add_argument("--epsilon-points", type=int, help="ε levels per term and range (optimize.pareto.epsilon_points)")
    c.set_defaults(run=run)


def _numbers(text: str | None, option: str, expected: str) -> list[float] | None:
    """The comma-separated numbers of a command-line option (None when not given)."""
    from rpo.errors import ProblemFileError

    if not text:
        return None
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ProblemFileError(f"{option} {text!r}: expected {expected}") from None


def _overridden(lp, a: argparse.Namespace):
    """The problem with the sweep settings given on the command line (validated as the YAML fields are)."""
    from pydantic import ValidationError

    from rpo.errors import ProblemFileError
    from rpo.problem.sweep import with_sweep_settings

    ranges = _numbers(a.design_ranges, "--design-ranges", "comma-separated numbers [mm], e.g. 8,10,12")
    factors = _numbers(a.load_factors, "--load-factors", "comma-separated numbers in [0, 1], e.g. 0.25,0.3")
    try:
        return with_sweep_settings(
            lp, ranges, a.divisions, a.epsilon_points, factors, knee_rrd_error_loaded_pct=a.knee_rrd_error_loaded_pct
        )
    except ValidationError as e:
        err = e.errors()[0]
        field = "--" + str(err["loc"][0]).replace("_", "-")
        raise ProblemFileError(
            f"{field}: {err['msg']} (optimize.pareto.{err['loc'][0]}); got {err.get('input')!r}"
        ) from None


def run(a: argparse.Namespace) -> Path:
    """Pareto front of a YAML problem: weighted-sum and ε-constraint sweeps, every point verified."""
    from rpo.problem import load_problem
    from rpo.problem.design_range import design_cases, design_ranges
    from rpo.problem.sweep import run_pareto_command
    from rpo.problem.workers import ClusterLost
    from rpo.rundir import claim_out

    if a.workers is not None and a.workers < 1:
        raise CliError(f"--workers {a.workers}: expected at least 1 worker process")
    scheduler = parse_scheduler(a.scheduler) if a.scheduler is not None else None
    lp = _overridden(load_problem(a.problem), a)
    out = Path(a.out) if a.out is not None else Path("results") / f"{lp.problem.name}_pareto"
    claim_out(out)  # before computing: refused when it holds an input, locked while the run writes
    where = (
        f"Dask scheduler {scheduler}"
        if scheduler
        else f"{a.workers or lp.problem.optimize.pareto.workers} local processes"
    )
    print(f"rpo pareto: {lp.problem.name} ({a.problem}) on {where}")
    if len(design_cases(lp)) == 1:
        print(
            f"  one design range (±{design_ranges(lp)[0]:g} mm) and one load factor: the front is that design's NLP "
            "sweep only; --design-ranges (optimize.pareto.design_ranges) makes the traverse a decision "
            "(docs/pareto.md)"
        )
    state: dict = {}

    def bar(done: int, total: int) -> None:
        if done == 0:  # the sweep starts: one step per NLP solve and one per verification
            if "bar" in state:
                state["bar"].close()
            state["bar"] = ProgressBar("sweep (solve + verify)", total)
            return
        state["bar"](done)

    try:
        sweep = run_pareto_command(lp, out, a.workers, scheduler, bar=bar)
    except ClusterLost as e:
        if e.rows:
            keep_partial(e, lp, out)
        raise
    if "bar" in state:
        state["bar"].close()
    s = sweep.summary
    skipped = f" ({s['skipped']} skipped)" if s.get("skipped") else ""
    print(
        f"  {s['points']} points{skipped}, "
        f"{s['verified']} verified, {s['nondominated']} non-dominated "
        f"({s['nondominated_removal_only']} removal-only; {s['merged']} repeats merged), "
        f"normalised hypervolume {s['hypervolume_normalised']:.4f}, {s['wall_time_s']:.0f} s"
    )
    if s["constant_objectives"]:
        print(f"  constant over the front (left out of the figures): {', '.join(s['constant_objectives'])}")
    print(
        f"  {s['goals_met']} meet every goal of the problem ({s['nondominated_goals_met']} non-dominated), "
        f"{s['usable']} also the stress goal ({s['nondominated_usable']} non-dominated)"
    )
    if sweep.knee:
        k = s["knee_row"]
        print(
            f"  knee {sweep.knee} (chosen among: {s['knee_among']}): design range ±{k['design_range_mm']:g} mm, "
            f"RRD error {k['verified_rrd_error_pct']:.3f} % "
            f"(at the service load {k['verified_rrd_error_loaded_pct']:.2f} % KP), "
            f"conicity {k['verified_conicity_3mm']:.4f}, p_max (BEM) {k['verified_p_max_mpa']:.0f} MPa "
            f"({abs(k['p_max_below_worn_pct']):.1f} % {'below' if k['p_max_below_worn_pct'] >= 0 else 'above'} "
            f"the worn rail's {s['worn_p_max']['bem_mpa']:.0f} MPa), "
            f"removal {k['min_removal_mm']:.3f} ... {k['max_removal_mm']:.3f} mm"
        )
    bem = s.get("knee_rrd_error_loaded_bem_pct")
    if bem:
        print(
            "  knee, loaded RRD error by the BEM: "
            + ", ".join(f"{float(q) / 1e3:.1f} kN {v:.2f} %" for q, v in bem.items())
        )
    for line in knee_check_lines(s, sweep.table):
        print(line)
    print(f"  -> {out}")
    return out


def knee_check_lines(summary: dict, table) -> list[str]:
    """What the knee's confirmation by the BEM (``summary["knee_bem"]``) found, a line per candidate passed over
    (its goals missed by the BEM, its RRD error above the knee's bound under load), and when none was confirmed."""
    from rpo.problem.front import KNEE_BOUND

    check = summary.get("knee_bem")
    if not check:
        return []
    bound = check.get("rrd_error_loaded_bound_pct")
    loaded = table.set_index("id").rrd_error_loaded_bem_pct
    lines = []
    for pid, reasons in check["rejected"].items():
        unmet = [r for r in reasons if r != KNEE_BOUND]
        above = (
            f"RRD error at the service load {loaded[pid]:.2f} % by the BEM, above the knee's bound of {bound:g} % "
            "(optimize.pareto.knee_rrd_error_loaded_pct)"
            if KNEE_BOUND in reasons
            else ""
        )
        if unmet:
            also = f"; also {above}" if above else ""
            lines.append(
                f"  {pid} meets every goal by Kik-Piotrowski but not by the BEM ({', '.join(unmet)}){also}: "
                "not the knee"
            )
        else:
            lines.append(f"  {pid}: {above}: not the knee")
    for pid, reasons in check.get("unmet", {}).items():
        lines.append(
            f"  the knee {pid} (no design meets every goal: chosen on the whole front) misses by the BEM: "
            + ", ".join("the bound under load" if r == KNEE_BOUND else r for r in reasons)
        )
    if check["confirmed"] is None and summary["knee_among"] != "front":
        lines.append(
            f"  the knee {summary['knee']} is not confirmed by the BEM: no candidate checked meets every goal"
            + (f" and the bound of {bound:g} % under load" if bound is not None else "")
        )
    return lines
