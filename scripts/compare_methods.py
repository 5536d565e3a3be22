"""Shooting against collocation on a problem's full NLP, from the same start (docs/optimization.md §5).

Both NLPs at the same node spacing, Ipopt tol 1e-7 with the acceptable-level exit off, IDAS 1e-10. The start is
the shooting NLP's screened candidate (or ``--start`` a JSON record of this script, its ``w0``). Written to
``--out`` (JSON): each method's status, iterations, wall time, variables and objective; each optimum evaluated by
the other method's objective (collocation's traced by IDAS; shooting's with its node states solved from the
trapezoidal rule by Newton); with ``--cross``, each method started from the other's optimum.

    PYTHONPATH=. python scripts/compare_methods.py problems/lma_cn60_worn_tread.yaml --step 0.25 --out cmp.json
"""

from __future__ import annotations

import argparse
import json
import time

import casadi as ca
import numpy as np

from rpo.optimize.nlp import DesignNLP, NLPResult
from rpo.problem import load_problem
from rpo.problem.optimize import problem_nlp, settings_of


def collocation_objective(col: DesignNLP, w: np.ndarray, p: np.ndarray) -> float:
    """Collocation's objective at the design ``w`` with its node states solving the transcription (Newton)."""
    rows = [i for i, b in enumerate(col.row_blocks) if b == "transcription"]
    nodes = ca.MX.sym("nodes", col.n_nodes)
    wq = ca.MX.sym("w", col.n_w)
    x = col.point(w)
    at = slice(col.n_w, col.n_w + col.n_nodes)
    tau = x[at.stop :]  # f_rrd's epigraph: no part of the transcription
    residual = ca.Function("transcription", [nodes, wq], [col.g_f(ca.vertcat(wq, nodes, tau), p)[rows]])
    root = ca.rootfinder("nodes", "newton", residual, {"abstol": 1e-10, "max_iter": 50})
    x[at] = np.array(root(x[at], w)).ravel()
    return float(col.fg_f(x, p)[0])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("problem")
    ap.add_argument("--step", type=float, default=0.25, help="node / output spacing [mm]")
    ap.add_argument("--max-iter", type=int, default=300)
    ap.add_argument("--start", help="JSON record of an earlier run: start from its w0")
    ap.add_argument("--cross", action="store_true", help="also start each method from the other's optimum")
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    lp = load_problem(a.problem)
    tight = dict(step=a.step, idas_tol=1e-10, ipopt_tol=1e-7, acceptable_iter=0, max_iter=a.max_iter)
    rec: dict = {"problem": a.problem, "step": a.step}
    nlps = {}
    for method in ("shooting", "collocation"):
        t = time.perf_counter()
        nlps[method] = problem_nlp(lp, settings_of(lp, method=method, **tight)).nlp
        rec[f"build_{method}_s"] = time.perf_counter() - t
    sho, col = nlps["shooting"], nlps["collocation"]
    p = np.concatenate([sho.weights_vector(sho.settings.weights), np.full(5, 1e6)])
    if a.start:
        w0 = np.array(json.load(open(a.start))["w0"])
    else:
        x0, rec["screening"] = sho.screen(p, sho.settings.screening)
        w0 = x0[: sho.n_w]
    rec["w0"] = w0.tolist()

    def summary(r: NLPResult, nlp: DesignNLP) -> dict:
        return {
            "status": r.status,
            "iterations": r.iterations,
            "wall_s": r.wall_time_s,
            "values": r.values,
            "terms": r.terms,
            "objective": float(nlp.fg_f(r.x_full, p)[0]),
            "w": r.w.tolist(),
        }

    res = {m: nlp.solve(start=w0) for m, nlp in nlps.items()}
    for m, r in res.items():
        rec[m] = summary(r, nlps[m])
        print(m, {k: rec[m][k] for k in ("status", "iterations", "wall_s", "objective")}, flush=True)
    ws, wc = res["shooting"].w, res["collocation"].w
    scale = sho.variables.scale
    rec["difference"] = {n: float((wc[i] - ws[i]) * scale[i]) for i, n in enumerate(sho.variables.names)}
    rec["collocation_optimum_by_idas"] = float(sho.fg_f(sho.point(wc), p)[0])
    rec["shooting_optimum_by_collocation"] = collocation_objective(col, ws, p)
    if a.cross:
        rec["collocation_from_shooting"] = summary(col.solve(start=ws), col)
        rec["shooting_from_collocation"] = summary(sho.solve(start=wc), sho)
    json.dump(rec, open(a.out, "w"), indent=1)
    print(json.dumps({k: v for k, v in rec.items() if k not in ("screening",)}, indent=1))


if __name__ == "__main__":
    main()
