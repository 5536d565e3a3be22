"""Command line interface: ``rpo contact``, ``rpo conicity``, ``rpo stress``, ``rpo design``, ``rpo optimize``.

Every user error ends with one message naming the file or option and what was
expected (exit status 2), and no partial output folder.
"""

from __future__ import annotations

import argparse
import io
import math
import os
import signal
import sys
import threading
import time
import traceback
import warnings
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, NoReturn

# only the standard library and light rpo modules at import time: main() must own SIGINT/SIGTERM before
# numpy/pandas/casadi load (an interrupt during those imports would otherwise print a traceback)
from rpo.errors import GoalsNotMet, Interrupted, RpoError, RpoWarning, SolveError, TrackError
from rpo.rundir import FORCE, check_out, clear_signals, received_signal, record_signal

if TYPE_CHECKING:
    import numpy as np


def builtin_hint() -> str:
    """The built-in profile names, exactly as the errors of :func:`rpo.profiles.resolve_profile` list them."""
    from rpo.profiles import BUILTIN_NAMES

    return f"a built-in profile ({', '.join(BUILTIN_NAMES)}) or a profile file"


class CliError(RpoError):
    """A command-line option is malformed."""


# -- option parsing ----------------------------------------------------------------------------------


def parse_range(text: str, option: str = "--y-range") -> np.ndarray:
    """``MIN:MAX:STEP`` [mm] -> array of displacements including both ends."""
    import numpy as np

    try:
        lo, hi, step = (float(x) for x in text.split(":"))
    except ValueError:
        raise CliError(f"{option} {text!r}: expected MIN:MAX:STEP in mm, e.g. -12:12:0.1") from None
    if not np.all(np.isfinite([lo, hi, step])):
        raise CliError(f"{option} {text!r}: expected finite numbers MIN:MAX:STEP in mm, e.g. -12:12:0.1")
    if not (step > 0 and hi > lo):
        raise CliError(f"{option} {text!r}: expected MIN < MAX and STEP > 0")
    n = int(np.floor((hi - lo) / step + 1e-9)) + 1
    if n < 3:
        raise CliError(
            f"{option} {text!r}: gives {n} position{'s' if n > 1 else ''}; at least 3 are needed "
            f"(make STEP smaller than (MAX - MIN) / 2)"
        )
    if n > 100000:
        raise CliError(f"{option} {text!r}: {n} positions is too many (at most 100000)")
    return np.round(lo + step * np.arange(n), 10)


#: the profile options of a pair command, and the names a per-file value may give them by
PROFILE_OPTIONS = ("--wheel-left", "--wheel-right", "--rail-left", "--rail-right")
_ALL_FILES = {
    "wheel": ("--wheel-left", "--wheel-right"),
    "rail": ("--rail-left", "--rail-right"),
    **{o[2:]: (o,) for o in PROFILE_OPTIONS},
}


#: metavar of the options that take a value per profile file
PER_FILE = "[WHO=]VALUE,..."


def per_file(
    option: str, text: str, default: str, choices: Sequence[str] | None, kind: str | None = None
) -> dict[str, str]:
    """An option's value for each profile option: ``VALUE`` for all, or per file ``WHO=VALUE,...``.

    ``WHO`` is ``wheel``, ``rail``, ``wheel-left``, ... (``kind`` None: an option for every file), or ``left`` /
    ``right`` (``kind`` "wheel" or "rail": an option for that kind's files only).  A bare ``VALUE`` may be
    combined with ``WHO=VALUE`` items; the most specific item wins (``m,wheel=mm``: wheels in mm, rails in m);
    files not named get ``default``.

    Returns
    -------
    dict
        Profile option (``"--rail-left"`` ...) -> value, for the files the option applies to.

    Raises
    ------
    CliError
        An unknown ``WHO``, a value not in ``choices``, or the same ``WHO`` given twice, naming ``option``.
    """
    if kind is None:
        who = {"": PROFILE_OPTIONS, **_ALL_FILES}
    else:
        who = {"": (f"--{kind}-left", f"--{kind}-right"), "left": (f"--{kind}-left",), "right": (f"--{kind}-right",)}
    names = ", ".join(k for k in who if k)
    values = dict.fromkeys(who[""], default)
    rank: dict[str, int] = {}
    seen: set[str] = set()
    for item in text.split(","):
        key, eq, value = (part.strip() for part in item.partition("="))
        if not eq:
            key, value = "", key
        if key not in who:
            raise CliError(
                f"{option} {text!r}: {key!r} names no file of this option (expected VALUE or WHO=VALUE, "
                f"WHO one of {names})"
            )
        if choices is not None and value not in choices:
            raise CliError(f"{option} {text!r}: {value!r} for {key or 'all files'}: expected {' or '.join(choices)}")
        if key in seen:
            raise CliError(f"{option} {text!r}: {repr(key) if key else 'a value for all files'} is given twice")
        seen.add(key)
        r = 0 if not key else (1 if len(who[key]) > 1 else 2)
        for o in who[key]:
            if rank.get(o, -1) < r:
                values[o], rank[o] = value, r
    return values


def add_pair_options(p: argparse.ArgumentParser) -> None:
    """Options shared by every command that builds a wheelset on a track."""
    g = p.add_argument_group("profiles")
    hint = builtin_hint()
    g.add_argument("--wheel", help=f"wheel on both sides: {hint} (default S1002)")
    g.add_argument("--wheel-left", help="left wheel (overrides --wheel)")
    g.add_argument("--wheel-right", help="right wheel (overrides --wheel)")
    g.add_argument("--rail", help=f"rail on both sides: {hint} (default 60E1)")
    g.add_argument("--rail-left", help="left rail (overrides --rail)")
    g.add_argument("--rail-right", help="right rail (overrides --rail)")
    f = p.add_argument_group(
        "profile files (text files; built-in profiles and SIMPACK files carry their own). Each value is for "
        "every file it concerns, or per file as WHO=VALUE,... (WHO: wheel, rail, wheel-left, rail-right ... for "
        "--units and --smooth; left, right for the others), e.g. --units wheel=mm,rail=m or "
        "--rail-lateral left=outward,right=inward; a bare value and WHO=VALUE combine, the more specific wins"
    )
    f.add_argument("--units", default="mm", metavar=PER_FILE, help="length unit of the profile files: mm or m")
    f.add_argument(
        "--wheel-lateral",
        metavar=PER_FILE,
        default="inward",
        help="sense of a wheel file's +y: inward = toward the flange (rpo's), outward, auto (from the flange)",
    )
    f.add_argument(
        "--wheel-vertical",
        metavar=PER_FILE,
        default="radius_increase",
        help="sense of a wheel file's +z: radius_increase (rpo's), radius_decrease, auto (from the flange)",
    )
    f.add_argument(
        "--rail-lateral",
        metavar=PER_FILE,
        default="inward",
        help="sense of a rail file's +y: inward = toward the gauge side (rpo's), outward = toward the field side",
    )
    f.add_argument(
        "--rail-vertical",
        metavar=PER_FILE,
        default="up",
        help="sense of a rail file's +z: up (rpo's), down (depth below the top), auto (from the convex head)",
    )
    f.add_argument(
        "--smooth",
        metavar=PER_FILE,
        default="auto",
        help="smoothing of measured points: auto (from the file's own noise; clean data unchanged), none, "
        "or a smoothing length in mm",
    )
    t = p.add_argument_group("track and wheelset")
    t.add_argument("--gauge", type=float, default=1435.0, help="track gauge [mm] (default 1435)")
    t.add_argument(
        "--gauge-depth",
        type=float,
        default=14.0,
        help="depth below the top of rail at which the gauge is measured [mm] (default 14)",
    )
    t.add_argument(
        "--flange-back",
        type=float,
        default=1360.0,
        help="distance between the wheels' back faces [mm] (default 1360)",
    )
    t.add_argument(
        "--taping-offset",
        type=float,
        default=70.0,
        help="taping line (wheel file origin) from the flange back [mm] (default 70)",
    )
    t.add_argument("--cant", default="1:40", help="rail inclination: 1:40, 1/40, 0 (rail file already canted)")
    t.add_argument("--radius", type=float, default=460.0, help="nominal rolling radius, both wheels [mm]")
    t.add_argument("--radius-left", type=float, help="left nominal rolling radius [mm]")
    t.add_argument("--radius-right", type=float, help="right nominal rolling radius [mm]")
    t.add_argument(
        "--placement",
        choices=("track", "assembled"),
        default="track",
        help="track: place rails by gauge point and cant; assembled: files already in one frame",
    )
    p.add_argument(
        "--y-range",
        default="-12:12:0.1",
        help="wheelset displacements MIN:MAX:STEP [mm]; write --y-range=-10:10:0.1 when MIN < 0",
    )
    p.add_argument(
        "--roll",
        choices=("rigid", "none"),
        default="rigid",
        help="rigid: the wheelset rolls (exact); none: no roll (the EN 15302 reference simplification)",
    )
    p.add_argument("--out", help="output folder (default results/<command>_<wheel>_<rail>)")


def build_pair(a: argparse.Namespace):
    """The WheelRailPair described by the options."""
    from rpo.contact.pair import WheelRailPair
    from rpo.profiles import FileConvention, Smoothing, resolve_profile
    from rpo.track import track_and_wheelset

    wl = a.wheel_left or a.wheel or "S1002"
    wr = a.wheel_right or a.wheel or "S1002"
    rl = a.rail_left or a.rail or "60E1"
    rr = a.rail_right or a.rail or "60E1"
    units = per_file("--units", a.units, "mm", ("mm", "m"))
    smooth = {
        o: Smoothing.parse(v, f"--smooth {o[2:]}" if "=" in a.smooth else "--smooth")
        for o, v in per_file("--smooth", a.smooth, "auto", None).items()
    }
    lateral = {
        **per_file("--wheel-lateral", a.wheel_lateral, "inward", ("inward", "outward", "auto"), "wheel"),
        **per_file("--rail-lateral", a.rail_lateral, "inward", ("inward", "outward"), "rail"),
    }
    vertical = {
        **per_file(
            "--wheel-vertical",
            a.wheel_vertical,
            "radius_increase",
            ("radius_increase", "radius_decrease", "auto"),
            "wheel",
        ),
        **per_file("--rail-vertical", a.rail_vertical, "up", ("up", "down", "auto"), "rail"),
    }
    profiles = {
        o: resolve_profile(
            v,
            o[2:].partition("-")[0],
            what=o,
            convention=FileConvention(lateral[o], vertical[o], units[o]),
            smoothing=smooth[o],
        )
        for o, v in zip(PROFILE_OPTIONS, (wl, wr, rl, rr), strict=True)
    }
    wheels = {o: profiles[o] for o in PROFILE_OPTIONS[:2]}
    rails = {o: profiles[o] for o in PROFILE_OPTIONS[2:]}
    for o, prof in {**wheels, **rails}.items():
        note = prof.source.partition("; noise ")[2]
        if "smoothed over" in note or "bins" in note:  # measured data: say what was done to them
            print(f"  {o} {Path(prof.source.split(' (')[0]).name}: noise {note}")
    try:
        track, ws = track_and_wheelset(
            a.gauge,
            a.gauge_depth,
            a.cant,
            a.flange_back,
            a.taping_offset,
            a.radius,
            a.radius_left,
            a.radius_right,
            cant_name="--cant",
        )
    except TrackError as e:
        raise CliError(f"track/wheelset options: {e}") from None
    if a.flange_back >= a.gauge:
        raise CliError(f"--flange-back {a.flange_back} mm must be smaller than --gauge {a.gauge} mm")
    pair = WheelRailPair(
        wheels["--wheel-left"],
        wheels["--wheel-right"],
        rails["--rail-left"],
        rails["--rail-right"],
        track,
        ws,
        a.placement,
    )
    return pair, {"wheel_left": wl, "wheel_right": wr, "rail_left": rl, "rail_right": rr}


def _default_out(command: str, names: dict[str, str]) -> Path:
    def stem(s: str) -> str:
        return Path(s).stem.replace(" ", "_")

    w = (
        stem(names["wheel_left"])
        if names["wheel_left"] == names["wheel_right"]
        else f"{stem(names['wheel_left'])}-{stem(names['wheel_right'])}"
    )
    r = (
        stem(names["rail_left"])
        if names["rail_left"] == names["rail_right"]
        else f"{stem(names['rail_left'])}-{stem(names['rail_right'])}"
    )
    return Path("results") / f"{command}_{w}_{r}"


def _pair_label(names: dict[str, str]) -> str:
    """``wheel / rail`` for a symmetric pair, ``left|right`` parts where the sides differ."""

    def part(kind: str) -> str:
        left, right = Path(names[f"{kind}_left"]).stem, Path(names[f"{kind}_right"]).stem
        return left if left == right else f"{left}|{right}"

    return f"{part('wheel')} / {part('rail')}"


def _settings(a: argparse.Namespace, names: dict[str, str]) -> dict:
    keep = (
        "gauge",
        "gauge_depth",
        "flange_back",
        "taping_offset",
        "cant",
        "radius",
        "radius_left",
        "radius_right",
        "placement",
        "y_range",
        "roll",
        "units",
        "wheel_lateral",
        "wheel_vertical",
        "rail_lateral",
        "rail_vertical",
        "smooth",
    )
    return {**names, **{k: getattr(a, k) for k in keep if hasattr(a, k)}}


# -- commands ------------------------------------------------------------------------------------------


def cmd_contact(a: argparse.Namespace, with_conicity: bool = True) -> Path:
    """Forward contact sweep (+ conicity): contact.csv, conicity.csv and figures."""
    import numpy as np

    from rpo import plotting
    from rpo.contact.sweep import contact_jumps, contact_sweep
    from rpo.plausibility import flange_climb_warnings, load_warnings, warn
    from rpo.rundir import run_directory, versions, write_json

    y_w = parse_range(a.y_range)
    load = getattr(a, "load", None)
    if load is not None and not (np.isfinite(load) and load > 0.0):
        raise CliError(f"--load {load}: expected a vertical wheel load > 0 N, e.g. --load 10000")
    pair, names = build_pair(a)
    t0 = time.perf_counter()
    table = contact_sweep(pair, y_w, roll=a.roll)
    t_contact = time.perf_counter() - t0
    loaded, t_loaded = None, 0.0
    notes = warn(load_warnings(load)) if load is not None else []
    if load is not None and a.load_model == "bem":
        bem_budget(table, load, a.grid, "per equilibrium pass")
    if load is not None:
        from rpo.contact.loaded import loaded_contact_sweep

        t1 = time.perf_counter()
        bars: dict[int, ProgressBar] = {}

        def progress(k: int, done: int, total: int) -> None:
            if k not in bars:
                bars[k] = ProgressBar(f"BEM patches, pass {k + 1}", total)
            bars[k](1)
            if done == total:
                bars[k].close()

        loaded = loaded_contact_sweep(table, load, model=a.load_model, grid=a.grid, progress=progress)
        t_loaded = time.perf_counter() - t1
    notes += warn(flange_climb_warnings(table))
    out = Path(a.out) if a.out else _default_out(a.command, names)
    with run_directory(out, command=a.command) as tmp:
        frame = table.to_dataframe() if loaded is None else loaded.beside_rigid()
        frame.to_csv(tmp / "contact.csv", index=False, float_format="%.9g")
        jumps = contact_jumps(table)
        jumps.to_csv(tmp / "jumps.csv", index=False, float_format="%.6g")
        label = _pair_label(names)
        plotting.save(
            plotting.contact_distribution(table, f"contact points: {label}"), tmp / "contact_distribution.png"
        )
        curves = [(f"{label}, rigid", table.y_w, table.delta_r)]
        if loaded is not None:
            curves.append((f"{label}, Q = {load / 1e3:g} kN ({a.load_model})", loaded.y_w, loaded.delta_r_loaded))
        plotting.save(plotting.delta_r(curves), tmp / "delta_r.png")
        plotting.save(plotting.contact_angles(table), tmp / "contact_angles.png")
        summary = {
            "command": a.command,
            "settings": _settings(a, names),
            "versions": versions(),
            "positions": int(y_w.size),
            "contact_wall_time_s": t_contact,
            "max_jump_mm": float(jumps["jump"].max()) if len(jumps) else 0.0,
            "multi_point_positions": int(np.sum((table.n_contact_left > 1) | (table.n_contact_right > 1))),
            "warnings": notes,
        }
        if with_conicity:
            from rpo.conicity import conicity_at, equivalent_conicity

            con = equivalent_conicity(table)
            con.to_dataframe().to_csv(tmp / "conicity.csv", index=False, float_format="%.6g")
            plotting.save(plotting.conicity([(label, con.to_dataframe())]), tmp / "conicity.png")
            summary["conicity_3mm"] = {
                m: conicity_at(table, 3.0, method=m) for m in ("klingel", "regression", "harmonic", "secant")
            }
        if loaded is not None:
            summary["loaded"] = {
                "load_n": load,
                "model": a.load_model,
                "wall_time_s": t_loaded,
                "conformal_positions": [float(v) for v in loaded.y_w[loaded.conformal]],
                "max_residual": float(np.max(loaded.residual)),
                "positions_with_status": int(np.count_nonzero(loaded.status != "")),
            }
            if with_conicity:
                summary["loaded"]["conicity_3mm_klingel"] = conicity_at((loaded.y_w, loaded.delta_r_loaded), 3.0)
        write_json(tmp / "summary.json", summary)
    print(f"rpo {a.command}: {y_w.size} positions in {t_contact * 1e3:.0f} ms -> {out}")
    if loaded is not None:
        print(
            f"  loaded contact, Q = {load:.0f} N per wheel ({a.load_model}): {t_loaded:.2f} s; conformal patches "
            f"at {int(np.count_nonzero(loaded.conformal))} of {y_w.size} positions"
        )
    if with_conicity:
        k = summary["conicity_3mm"]["klingel"]
        print(f"  equivalent conicity at 3 mm (EN 15302 Klingel): {k:.4f}")
    if len(jumps):
        print(f"  contact jumps > 1 mm: {len(jumps)} (largest {summary['max_jump_mm']:.2f} mm), see jumps.csv")
    return out


def bem_budget(table, load: float, grid: float, scope: str = ""):
    """Estimate the BEM cost of a sweep before running it; refuse it above the limit, announce it when long.

    Returns the :class:`rpo.stress.cost.BemEstimate`; raises CliError naming ``--grid`` when one contact would
    need more than :data:`rpo.stress.cost.MAX_CELLS` cells.
    """
    from rpo.stress import stress_sweep
    from rpo.stress.cost import MAX_CELLS, estimate_bem

    if not 0.0 < grid <= 2.0:
        raise CliError(f"--grid {grid}: expected a BEM cell size in (0, 2] mm (default 0.2)")
    est = estimate_bem(stress_sweep(table, load=load, models=("kp",)).to_dataframe(), grid)
    what = f"{est.describe()}{' ' + scope if scope else ''}"
    if est.too_large:
        raise CliError(
            f"--grid {grid}: the BEM would need {what}; more than {MAX_CELLS:.0e} cells for one contact is "
            f"refused — use --grid {est.finest_allowed_grid()} or coarser"
        )
    if est.seconds > 5.0:
        print(f"  BEM estimate: {what}")
    return est


class ProgressBar:
    """A progress bar on stdout for long loops: redrawn in place on a terminal, every 10 % otherwise.

    Call it with the number of items just finished; :meth:`close` ends the line.
    """

    def __init__(self, label: str, total: int, stream=None) -> None:
        self.label, self.total, self.done = label, max(int(total), 1), 0
        self.stream = stream or sys.stdout
        self.tty = self.stream.isatty()
        self.t0 = time.perf_counter()
        self.shown = -1

    def __call__(self, n: int = 1) -> None:
        self.done += n
        frac = min(self.done / self.total, 1.0)
        dt = time.perf_counter() - self.t0
        if self.tty:
            bar = "#" * int(30 * frac)
            print(f"\r  {self.label} [{bar:<30}] {self.done}/{self.total}, {dt:.0f} s", end="", file=self.stream)
            self.stream.flush()
        elif int(10 * frac) > self.shown:
            self.shown = int(10 * frac)
            print(f"  {self.label}: {100 * frac:.0f} % ({self.done}/{self.total}, {dt:.0f} s)", file=self.stream)

    def close(self) -> None:
        """End the bar's line (terminal only)."""
        if self.tty:
            print(file=self.stream)


def parse_models(text: str) -> tuple[str, ...]:
    """``hertz,kp,bem`` -> tuple of stress model names."""
    models = tuple(m.strip().lower() for m in text.split(",") if m.strip())
    bad = [m for m in models if m not in ("hertz", "kp", "bem")]
    if bad or not models:
        raise CliError(f"--model {text!r}: expected a comma-separated list of hertz, kp, bem")
    return models


def parse_positions(text: str, option: str) -> list[float]:
    """``0,4.5,-6`` -> list of displacements [mm]."""
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        values = [float("nan")]
    if not all(math.isfinite(v) for v in values):
        raise CliError(f"{option} {text!r}: expected comma-separated displacements in mm, e.g. 0,6")
    return values


def _finite_max(v: np.ndarray) -> float | None:
    """Largest finite value, or None when a model applies nowhere (e.g. Hertz on conformal contact)."""
    import numpy as np

    ok = np.isfinite(v)
    return float(v[ok].max()) if ok.any() else None


def _valid(rows, model: str) -> np.ndarray:
    """p_max of ``model`` where it is valid (Hertz: where its assumptions hold) [MPa]."""
    if model == "hertz":
        rows = rows[rows.hertz_status == ""]
    return rows[f"p_max_{model}"].to_numpy(float)


def cmd_stress(a: argparse.Namespace) -> Path:
    """Normal contact stress along the sweep: stress.csv, contact.csv, p_max and pressure-map figures."""
    import numpy as np

    from rpo import plotting
    from rpo.contact.sweep import contact_sweep
    from rpo.plausibility import flange_climb_warnings, load_warnings, pressure_warnings, warn
    from rpo.rundir import run_directory, versions, write_json
    from rpo.stress import pressure_maps, stress_sweep

    y_w = parse_range(a.y_range)
    models = parse_models(a.model)
    maps_at = parse_positions(a.maps, "--maps")
    pair, names = build_pair(a)
    t0 = time.perf_counter()
    notes = warn(load_warnings(a.load))
    table = contact_sweep(pair, y_w, roll=a.roll)
    for y in maps_at:
        if np.min(np.abs(table.y_w - y)) > 1e-6:
            raise CliError(f"--maps {y}: not a position of the sweep {a.y_range}")
    notes += warn(flange_climb_warnings(table))
    bar = None
    if "bem" in models:
        est = bem_budget(table, a.load, a.grid)
        if est.seconds > 5.0:
            bar = ProgressBar("BEM contacts", est.contacts)
    stress = stress_sweep(table, load=a.load, models=models, grid=a.grid, progress=bar)
    if bar is not None:
        bar.close()
    notes += warn(pressure_warnings(stress.to_dataframe()))
    wall = time.perf_counter() - t0
    out = Path(a.out) if a.out else _default_out(a.command, names)
    label = _pair_label(names)
    with run_directory(out, command=a.command) as tmp:
        df = stress.to_dataframe()
        df.to_csv(tmp / "stress.csv", index=False, float_format="%.6g")
        table.to_dataframe().to_csv(tmp / "contact.csv", index=False, float_format="%.9g")
        plotting.save(
            plotting.stress_pmax([(label, df)], f"maximum normal pressure, Q = {a.load / 1e3:.1f} kN"),
            tmp / "p_max.png",
        )
        field = "bem" if "bem" in models else "kp"
        for y in maps_at:
            for side in ("left", "right"):
                maps = pressure_maps(table, y, side, load=a.load, model=field, grid=a.grid)
                plotting.save(
                    plotting.pressure_map(maps, f"{label}: {side} wheel at y_w = {y} mm"),
                    tmp / f"pressure_{side}_{y:+.1f}.png",
                )
        main_rows = df[df.contact == 0]
        summary = {
            "command": "stress",
            "settings": {**_settings(a, names), "load": a.load, "models": models, "grid": a.grid},
            "versions": versions(),
            "wall_time_s": wall,
            "p_max_mpa": {m: _finite_max(_valid(main_rows, m)) for m in models},
            "warnings": notes,
        }
        write_json(tmp / "summary.json", summary)
    print(f"rpo stress: {y_w.size} positions, models {', '.join(models)}, {wall:.2f} s -> {out}")
    for m, v in summary["p_max_mpa"].items():
        print(f"  largest p_max ({m}): " + (f"{v:.0f} MPa" if v is not None else "its assumptions hold nowhere"))
    off = main_rows[main_rows.hertz_status != ""] if "hertz" in models else main_rows.iloc[:0]
    if len(off):
        print(f"  Hertz outside its assumptions at {len(off)} of {len(main_rows)} main contacts (hertz_status)")
    return out


def cmd_design(a: argparse.Namespace) -> Path:
    """Inverse design of a YAML problem: rails, targets, verification, summary and figures."""
    from rpo.problem import load_problem
    from rpo.problem.run import run_design

    lp = load_problem(a.problem)
    out = Path(a.out) if a.out else Path("results") / lp.problem.name
    print(f"rpo design: {lp.problem.name} ({a.problem})")
    run = run_design(lp, out)
    _report_design(run.summary, out)
    return out


def _report_design(s: dict, out: Path) -> None:
    """Print a design summary; raise GoalsNotMet (exit 3) if a goal is not met."""
    from rpo.problem.run import unmet_goals

    print(
        f"  RRD error {s['rrd_error_pct']:.3f} % over |y_w| <= {s['design_range_mm'][1]} mm; "
        f"conicity at 3 mm {s['conicity_3mm_original']:.4f} -> {s['conicity_3mm']:.4f}"
    )
    print(
        f"  removal {s['min_removal_mm']:.3f} ... {s['max_removal_mm']:.3f} mm; largest contact jump "
        f"{s['max_jump_mm_original']:.2f} -> {s['max_jump_mm']:.2f} mm"
    )
    t = s["timings_s"]
    print(
        f"  time: contact + design + verification {s['wall_time_s']:.2f} s, stress verification "
        f"{t.get('stress_verification', 0.0):.2f} s, files and figures {t.get('files_and_figures', 0.0):.2f} s"
    )
    for name, g in s["goals"].items():
        print(f"  goal {name} {g['goal']}: {'met' if g['met'] else 'NOT met'}")
    for issue in s["issues"]:
        print(f"  note: {issue}")
    print(f"  -> {out}")
    unmet = unmet_goals(s)
    if unmet:
        raise GoalsNotMet(unmet)


def cmd_optimize(a: argparse.Namespace) -> Path:
    """Design NLP of a YAML problem (Ipopt around the IDAS-integrated DAE), then the design of the optimum."""
    from rpo.problem import load_problem
    from rpo.problem.optimize import run_optimize

    lp = load_problem(a.problem)
    out = Path(a.out) if a.out else Path("results") / f"{lp.problem.name}_optimize"
    print(f"rpo optimize: {lp.problem.name} ({a.problem}), method {lp.problem.optimize.method}")
    run, result = run_optimize(lp, out)
    for name in ("f_rrd", "f_conicity", "f_stress", "f_removal"):
        print(f"  {name}: {result.terms_start[name]:.4g} -> {result.terms[name]:.4g}")
    print("  optimum: " + ", ".join(f"{k} = {v:.5g}" for k, v in result.values.items()))
    _report_design(run.summary, out)
    return out


def cmd_dynamics(a: argparse.Namespace) -> Path:
    """Vehicle dynamics of a YAML problem's dynamics block: old vs new rails (rpo.dynamics)."""
    from rpo.problem.dynamics import run_dynamics, unmet_verdicts

    print(f"rpo dynamics: {a.problem}")
    comp, out = run_dynamics(a.problem, Path(a.out) if a.out else None)
    s = comp.summary
    for key, unit in (
        ("critical_speed_kmh", "km/h"),
        ("max_lateral_force_n", "N"),
        ("mean_wear_index_n", "N"),
        ("max_abs_y_w_mm", "mm"),
        ("rms_acc_lat_carbody", "m/s2"),
    ):
        v = s.get(key) or {}
        print(f"  {key}: " + ", ".join(f"{r} {v[r]:.4g} {unit}" for r in ("old", "new") if v.get(r) is not None))
    for k, ok in (s.get("verdict") or {}).items():
        print(f"  {k}: {ok}")
    print(f"  {s['wall_time_s']:.1f} s -> {out}")
    unmet = unmet_verdicts(s)
    if unmet:  # results written: exit 3, as rpo design does for a goal not met
        raise GoalsNotMet(unmet)
    return out


def cmd_pareto(a: argparse.Namespace) -> Path:
    """Pareto front of a YAML problem: weighted-sum and ε-constraint sweeps, every point verified."""
    from rpo.problem import load_problem
    from rpo.problem.pareto import run_pareto_command

    lp = load_problem(a.problem)
    out = Path(a.out) if a.out else Path("results") / f"{lp.problem.name}_pareto"
    where = (
        f"Dask scheduler {a.scheduler}"
        if a.scheduler
        else f"{a.workers or lp.problem.optimize.pareto.workers} local processes"
    )
    print(f"rpo pareto: {lp.problem.name} ({a.problem}) on {where}")
    state: dict = {}

    def bar(done: int, total: int) -> None:
        if done == 0:  # the sweep starts: one step per NLP solve and one per verification
            if "bar" in state:
                state["bar"].close()
            state["bar"] = ProgressBar("sweep (solve + verify)", total)
            return
        state["bar"](done)

    run = run_pareto_command(lp, out, a.workers, a.scheduler, bar=bar)
    if "bar" in state:
        state["bar"].close()
    s = run.summary
    skipped = f" ({s['skipped']} skipped)" if s.get("skipped") else ""
    print(
        f"  {s['points']} points{skipped}, "
        f"{s['verified']} verified, {s['nondominated']} non-dominated "
        f"({s['nondominated_removal_only']} removal-only), hypervolume {s['hypervolume']:.4g}, {s['wall_time_s']:.0f} s"
    )
    print(
        f"  {s['goals_met']} meet every goal of the problem ({s['nondominated_goals_met']} non-dominated), "
        f"{s['usable']} also the stress goal ({s['nondominated_usable']} non-dominated)"
    )
    if run.knee:
        k = s["knee_row"]
        print(
            f"  knee {run.knee} (chosen among: {s['knee_among']}): RRD error {k['verified_rrd_error_pct']:.3f} %, "
            f"conicity {k['verified_conicity_3mm']:.4f}, p_max (BEM) {k['verified_p_max_mpa']:.0f} MPa "
            f"({abs(k['p_max_below_worn_pct']):.1f} % {'below' if k['p_max_below_worn_pct'] >= 0 else 'above'} "
            f"the worn rail's {s['worn_p_max']['bem_mpa']:.0f} MPa), "
            f"removal {k['min_removal_mm']:.3f} ... {k['max_removal_mm']:.3f} mm"
        )
    print(f"  -> {out}")
    return out


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit 2) and the defaults shown in every ``--help``."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("formatter_class", _DefaultsFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


class _DefaultsFormatter(argparse.HelpFormatter):
    """Appends ``(default: X)`` to every option whose help does not state its default already."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        d = action.default
        if (
            action.option_strings
            and d not in (None, False, argparse.SUPPRESS)
            and "default" not in text.lower()
            and not isinstance(action, argparse._VersionAction | argparse._HelpAction)
        ):
            text += " (default: %(default)s)"
        return text


def finite_float(text: str) -> float:
    """argparse type of every number option: a finite float (``nan``, ``inf`` refused)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return v


def build_parser() -> argparse.ArgumentParser:
    """The ``rpo`` parser; every sub-command with ``--out`` also gets ``--force``."""
    import rpo
    from rpo.contact.materials import DEFAULT_WHEEL_LOAD

    p = _Parser(prog="rpo", description="Rail grinding profile design from wheel-rail contact.")
    p.add_argument("--version", action="version", version=f"rpo {rpo.__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    c = sub.add_parser("contact", help="forward contact geometry over a lateral sweep (and conicity)")
    add_pair_options(c)
    c.add_argument(
        "--load",
        type=float,
        help="also the loaded contact at this vertical wheel load Q per wheel [N] (docs/loaded_contact.md)",
    )
    c.add_argument(
        "--load-model",
        choices=("kp", "bem"),
        default="kp",
        help="elastic patches of the loaded contact: kp (Kik-Piotrowski, fast) or bem (half-space reference)",
    )
    c.add_argument("--grid", type=float, default=0.2, help="BEM cell size of --load-model bem [mm]")
    c.set_defaults(run=cmd_contact)

    c = sub.add_parser("conicity", help="equivalent conicity (EN 15302) of a wheelset on a track")
    add_pair_options(c)
    c.set_defaults(run=cmd_contact)

    c = sub.add_parser("stress", help="normal contact stress (Hertz, Kik-Piotrowski, BEM) along the sweep")
    add_pair_options(c)
    c.add_argument(
        "--load",
        type=float,
        default=DEFAULT_WHEEL_LOAD,
        help=f"vertical wheel load Q per wheel [N] (default {DEFAULT_WHEEL_LOAD:.1f}: half a 17 t axle)",
    )
    c.add_argument("--model", default="hertz,kp", help="stress models: any of hertz,kp,bem (default hertz,kp)")
    c.add_argument("--grid", type=float, default=0.2, help="BEM cell size [mm] (default 0.2)")
    c.add_argument("--maps", default="0", help="y_w positions of the pressure-map figures [mm], e.g. 0,6")
    c.set_defaults(run=cmd_stress)

    c = sub.add_parser("design", help="design grinding profiles from a YAML problem (DAE + IDAS), verified")
    c.add_argument("problem", help="YAML design problem, e.g. problems/lma_cn60_worn.yaml")
    c.add_argument("--out", help="output folder (default results/<problem name>)")
    c.set_defaults(run=cmd_design)

    c = sub.add_parser("dynamics", help="vehicle dynamics on old and new rails through a track (e.g. a turnout)")
    c.add_argument("problem", help="YAML problem with a dynamics block, e.g. problems/lma_cn60_turnout.yaml")
    c.add_argument("--out", help="output folder (default results/<problem name>)")
    c.set_defaults(run=cmd_dynamics)

    c = sub.add_parser("optimize", help="choose ΔR* and band by the design NLP (Ipopt, IDAS in the graph), verified")
    c.add_argument("problem", help="YAML design problem (its optional optimize: block sets the NLP)")
    c.add_argument("--out", help="output folder (default results/<problem name>_optimize)")
    c.set_defaults(run=cmd_optimize)

    c = sub.add_parser("pareto", help="Pareto front of grinding designs (weighted sum + ε-constraint), verified")
    c.add_argument("problem", help="YAML design problem (optimize.pareto sets the sweep)")
    c.add_argument("--out", help="output folder (default results/<problem name>_pareto)")
    c.add_argument("--workers", type=int, help="local worker processes (default optimize.pareto.workers)")
    c.add_argument("--scheduler", help="address of an existing Dask scheduler, e.g. tcp://host:8786")
    c.set_defaults(run=cmd_pareto)

    for sp in sub.choices.values():
        for action in sp._actions:  # every number option: nan and inf are refused, naming the option
            if action.type is float:
                action.type = finite_float
        if "--out" in sp._option_string_actions and "--force" not in sp._option_string_actions:
            sp.add_argument(
                "--force",
                action="store_true",
                help="replace --out even when it is a file or a non-empty folder that no rpo run wrote",
            )
    return p


@contextmanager
def _interrupts_as_exceptions() -> Iterator[None]:
    """While a command runs, SIGINT raises KeyboardInterrupt and SIGTERM :class:`Interrupted`.

    Each signal is also recorded (:func:`rpo.rundir.record_signal`), so that no run folder is published after it
    even when a library swallows the exception, and ``sys.stderr`` is muted from then on: whatever a library
    prints about the interruption is noise; main() reports it in one line.
    """
    clear_signals()
    real_stderr = sys.stderr
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def on_signal(signum: int, frame: object) -> None:
        record_signal(signum)
        sys.stderr = io.StringIO()
        if signum == signal.SIGINT:
            raise KeyboardInterrupt
        raise Interrupted(signum)

    old_term = signal.signal(signal.SIGTERM, on_signal)
    old_int = signal.getsignal(signal.SIGINT)
    if old_int in (signal.SIG_DFL, signal.default_int_handler):  # SIG_IGN (nohup) stays ignored
        signal.signal(signal.SIGINT, on_signal)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old_term)
        signal.signal(signal.SIGINT, old_int)
        sys.stderr = real_stderr


@contextmanager
def _warnings_as_lines(name: str) -> Iterator[None]:
    """Plausibility warnings (:class:`RpoWarning`) print as one line ``rpo <command>: warning: ...``."""

    def show(message, category, filename, lineno, file=None, line=None) -> None:
        if issubclass(category, RpoWarning):
            print(f"{name}: warning: {message}", file=sys.stderr)
        else:
            old_show(message, category, filename, lineno, file, line)

    old_show = warnings.showwarning
    with warnings.catch_warnings():
        warnings.simplefilter("always", RpoWarning)
        warnings.showwarning = show
        yield


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``rpo`` console script; returns the exit status (README, "Exit codes").

    0 success (all goals met), 2 bad input, 3 completed but a goal not met (results written),
    4 a solver failed (stage named, nothing written), 130 SIGINT, 143 SIGTERM, 1 an internal error (a bug).
    Commands signal 3 by raising :class:`rpo.errors.GoalsNotMet` and 4 by :class:`rpo.errors.SolveError`.
    """
    name = "rpo"
    token = None
    stderr = sys.stderr

    def say(text: str) -> None:
        print(f"{name}: {text}", file=stderr)

    try:
        with _interrupts_as_exceptions():
            try:
                a = build_parser().parse_args(argv)
            except SystemExit as e:  # --help, --version (0) and option errors (2)
                return int(e.code or 0)
            name = f"rpo {a.command}"
            token = FORCE.set(bool(getattr(a, "force", False)))
            with _warnings_as_lines(name):
                if getattr(a, "out", None):
                    check_out(a.out)  # refuse an unusable --out before any computation
                a.run(a)
    except BaseException as e:  # every way a command can end is mapped to an exit status here
        return _exit_status(e, say)
    finally:
        if token is not None:
            FORCE.reset(token)
    sig = received_signal()  # an interrupt a library swallowed, after the results were complete
    if sig is not None:
        return _exit_status(KeyboardInterrupt() if sig == signal.SIGINT else Interrupted(sig), say)
    return 0


def _exit_status(e: BaseException, say: Callable[[str], None]) -> int:
    """Report how a command ended (one line) and return its exit status."""
    sig = received_signal()
    if sig is not None or isinstance(e, KeyboardInterrupt | Interrupted):
        # an interrupt wins over what it caused (e.g. Ipopt failing because its callback was interrupted)
        sig = sig if sig is not None else (e.signum if isinstance(e, Interrupted) else signal.SIGINT)
        how = "interrupted" if sig == signal.SIGINT else "terminated"
        say(f"{how} ({signal.Signals(sig).name}); no partial output left")
        return 128 + int(sig)
    if isinstance(e, SystemExit | GeneratorExit):
        raise e
    if isinstance(e, GoalsNotMet):
        say(f"{e} (results written)")
        return e.exit_code
    if isinstance(e, SolveError):
        say(f"solver failed, nothing written: {e}")
        return e.exit_code
    if isinstance(e, RpoError):
        say(f"error: {e}")
        return e.exit_code
    if isinstance(e, OSError):
        say(f"error: {e.strerror or e}: {e.filename or ''}")
        return 2
    if isinstance(e, MemoryError):
        say("error: out of memory (reduce the sweep, the BEM grid or the number of positions)")
        return 2
    if not isinstance(e, Exception) or os.environ.get("RPO_TRACEBACK"):
        raise e
    tb = traceback.extract_tb(e.__traceback__)[-1]  # a bug: one line, the traceback on request
    say(
        f"internal error (a bug in rpo, please report): {type(e).__name__}: {e} "
        f"[{Path(tb.filename).name}:{tb.lineno}; set RPO_TRACEBACK=1 for the traceback]"
    )
    return 1


if __name__ == "__main__":
    raise SystemExit(main())
