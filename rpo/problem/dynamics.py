"""``rpo dynamics``: a dynamics problem's block run on the old rails and on the rails its design problem designs.

The passages, the verdict and the files are :mod:`rpo.problem.dynamics_verify`'s (which ``rpo design``
and ``rpo pareto`` use too); this module adds what only the command does: loading a dynamics problem,
designing the new rails (``rails: design``: a worker task beside the old rails' contact fields), publishing
the run directory and ending with :class:`rpo.errors.GoalsNotMet` (exit 3) when the new rails are worse on
a criterion.
"""

from __future__ import annotations

from pathlib import Path

from rpo.contact.pair import WheelRailPair
from rpo.errors import GoalsNotMet, ProblemFileError
from rpo.problem.dynamics_verify import DynamicsRun, solve_dynamics, unmet_verdicts, verdicts, write_dynamics
from rpo.problem.loader import LoadedProblem
from rpo.problem.schema import DynamicsSpec
from rpo.rundir import run_directory, versions, write_json

__all__ = ["design_rails", "load_dynamics", "run_dynamics", "unmet_verdicts"]


def load_dynamics(path: Path | str) -> tuple[LoadedProblem, DynamicsSpec, str]:
    """A dynamics problem (``design_problem`` + ``dynamics``) or a design problem with a dynamics block.

    Returns the design problem, the dynamics block and the run name.
    """
    from rpo.problem.loader import load_problem
    from rpo.problem.schema import DynamicsProblem
    from rpo.problem.yamlfile import load_yaml, validate

    path = Path(path)
    data, lines = load_yaml(path, "dynamics problem")
    if isinstance(data, dict) and "design_problem" in data:
        dp = validate(DynamicsProblem, data, lines, path, "dynamics problem")
        return load_problem(path.parent / dp.design_problem), dp.dynamics, dp.name
    lp = load_problem(path)
    if lp.problem.dynamics is None:
        raise ProblemFileError(
            f"{path}: no dynamics block (add one, or write a dynamics problem with design_problem: and dynamics:)"
        )
    return lp, lp.problem.dynamics, lp.problem.name


def design_rails(lp: LoadedProblem) -> WheelRailPair:
    """Task: the wheelset on the rails the design problem ``lp`` designs (``rails: design``): its design and
    rigid verification, without the loaded verification, which reports on the rails but does not shape them."""
    from rpo.problem.run import solve

    return solve(lp, progress=lambda _m: None, loaded=False).design.new_pair()


def run_dynamics(path: Path | str, out: Path | None = None, progress=print) -> tuple[DynamicsRun, Path]:
    """``rpo dynamics``: load, design the new rails if asked, run, publish into ``out`` (default
    ``results/<name>``); raise GoalsNotMet after publishing when the new rails are worse on a criterion."""
    import yaml

    path = Path(path)
    lp, spec, name = load_dynamics(path)
    out = Path(out) if out else Path("results") / name
    run = solve_dynamics(lp, spec, progress=progress, base=path.parent, design=design_rails)
    with run_directory(out, command="dynamics", problem=str(path)) as tmp:
        progress("  writing results and figures ...")
        write_dynamics(run, tmp)
        write_json(
            tmp / "summary.json",
            {"problem": name, "design_problem": str(lp.path), **run.summary, "versions": versions()},
        )
        (tmp / "resolved.yaml").write_text(
            yaml.safe_dump({"design_problem": str(lp.path), "dynamics": spec.model_dump(mode="json")}, sort_keys=False)
        )
    for _, metric, where, v, _met in verdicts(run.summary):
        progress(
            f"  {where}: {metric} old {v['old']:.4g}, new {v['new']:.4g}, new/old {v['ratio']:.3f} "
            f"({v['ratio_range'][0]:.3f}..{v['ratio_range'][1]:.3f} over {len(v['seeds'])} seeds)"
        )
    unmet = unmet_verdicts(run.summary)
    if unmet:
        raise GoalsNotMet(unmet)
    return run, out
