"""Figures of a run, in the paper's manner, drawn headless (matplotlib's Agg backend).

Every function reads run directories (``summary.json`` + ``timeseries.csv``), so figures can
be made again, or compared, long after the runs.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from . import params as params_mod  # noqa: E402
from . import schemas  # noqa: E402
from .errors import InputError  # noqa: E402
from .params import W1_NAMES, WP_NAMES, WQ_NAMES, WR_NAMES, WU_NAMES  # noqa: E402
from .record import surface_columns  # noqa: E402

FIGSIZE = (9.0, 6.5)
DPI = 100
SURFACES = (("da", "aileron"), ("dr", "rudder"), ("de", "elevator"))
FIGURE_NAMES = ("roll_rate.png", "outputs.png", "errors.png", "controls.png", "estimates.png")   # figure_set's


class Run:
    """A run directory: its summary and time series (columns by header name)."""

    def __init__(self, directory: str | Path) -> None:
        self.dir = Path(directory)
        try:
            summary = json.loads((self.dir / "summary.json").read_text())
            with open(self.dir / "timeseries.csv", newline="") as f:
                rows = list(csv.reader(f))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError, csv.Error) as exc:
            raise InputError(f"{self.dir} is not a run directory (summary.json, timeseries.csv): {exc}") from None
        self.summary = schemas.validate(schemas.RunSummary, summary, str(self.dir / "summary.json")).model_dump()
        self.outputs = self.summary["outputs"]
        where = self.dir / "timeseries.csv"
        if len(rows) < 2:
            raise InputError(f"{where} holds no samples")
        needed = ["t", "p_deg_s"] + [f"{c}_deg" for n in self.outputs for c in (n, f"{n}_c", f"e_{n}")] + \
            surface_columns(self.summary.get("surface_units") or ["rad"] * 3)[0]
        missing = [c for c in needed if c not in rows[0]]
        if missing:
            raise InputError(f"{where}: no column {missing[0]!r}")
        if any(len(r) != len(rows[0]) for r in rows[1:]):
            raise InputError(f"{where}: rows of different lengths (a truncated file?)")
        try:
            data = np.array(rows[1:], dtype=float)
        except ValueError as exc:
            raise InputError(f"{where}: {exc}") from None
        self.columns = {name: data[:, i] for i, name in enumerate(rows[0])}

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    @property
    def t(self) -> np.ndarray:
        return self.columns["t"]

    @property
    def label(self) -> str:
        s = self.summary
        tags = [s["plant"]]
        if s.get("oracle"):
            tags.append("oracle")
        elif not s.get("adapt", True):
            tags.append("no adaptation")
        return f"{s['maneuver']}, {' '.join(tags)}, {s['fc']}"

    @property
    def title(self) -> str:
        s = self.summary
        return f"{s['plant']} {s['aircraft']} at {s['fc']}, {s['maneuver']}"

    def truth(self) -> params_mod.ParameterSet | None:
        """The identified parameter set of the run's aircraft and flight condition, if readable."""
        try:
            return params_mod.load(self.summary["params"])
        except (InputError, KeyError):
            return None


def _finish(fig, path: Path, title: str) -> Path:
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def _diverged_mark(ax, run: Run) -> None:
    """A diverged run's end: a dotted red line, named in the legend with when and why."""
    s = run.summary
    if s.get("diverged"):
        ax.axvline(s["diverged_at_s"], color="r", ls=":", lw=1,
                   label=f"diverged at {s['diverged_at_s']:.3f} s: {s.get('reason', '')}")


def roll_rate(runs: list[Run], path: Path) -> Path:
    """Fig. 1a: roll rate."""
    fig, ax = plt.subplots(figsize=(FIGSIZE[0], 3.5))
    for run in runs:
        ax.plot(run.t, run["p_deg_s"], label=run.label)
        _diverged_mark(ax, run)
    ax.set(xlabel="t (s)", ylabel="p (deg/s)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    return _finish(fig, path, f"Roll rate: {runs[0].title}" if len(runs) == 1 else "Roll rate")


def _three_panels(runs: list[Run], path: Path, panels, title: str, command: bool = False) -> Path:
    """Three stacked panels, one curve a run: ``panels`` is (column, y label) or (column, y label,
    factor on the column) for each."""
    fig, axes = plt.subplots(3, 1, figsize=FIGSIZE, sharex=True)
    for ax, (column, ylabel, *factor) in zip(axes, panels):
        for i, run in enumerate(runs):
            ax.plot(run.t, run[column] * (factor[0] if factor else 1.0), label=run.label)
            if command and i == 0:
                ax.plot(run.t, run[column.replace("_deg", "_c_deg")], "k--", lw=1, label="command")
            _diverged_mark(ax, run)
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=7)
    axes[-1].set_xlabel("t (s)")
    return _finish(fig, path, f"{title}: {runs[0].title}" if len(runs) == 1 else title)


def outputs(runs: list[Run], path: Path) -> Path:
    """Fig. 1b-d / 3a: each output against its command."""
    return _three_panels(runs, path, [(f"{n}_deg", f"{n} (deg)") for n in runs[0].outputs], "Outputs and commands",
                         command=True)


def errors(runs: list[Run], path: Path) -> Path:
    """Fig. 1e-g / 2 / 3b: tracking errors."""
    return _three_panels(runs, path, [(f"e_{n}_deg", f"e_{n} (deg)") for n in runs[0].outputs], "Tracking errors")


def surface_panels(run: Run) -> list[tuple[str, str, str, float]]:
    """(command column, position column, y label, factor) of each surface: the time series holds a
    surface in radians in degrees and a normalised one (``surface_units`` "norm") in its own units;
    ``factor`` takes the summary's trim and limits (degrees of the surface's units) to the column's."""
    units = run.summary.get("surface_units") or ["rad"] * 3
    commanded, positions = surface_columns(units)
    return [(c, pos, f"{long} {short} (deg)" if unit == "rad" else f"{long} {short} (normalised)",
             1.0 if unit == "rad" else math.pi / 180.0)
            for (short, long), unit, c, pos in zip(SURFACES, units, commanded, positions)]


def _flown_limits(ax, values: list[np.ndarray], margin: float = 0.08) -> None:
    """The y axis over what was flown (``values``), not what a diverging law asked for."""
    lo = min(float(np.min(v)) for v in values)
    hi = max(float(np.max(v)) for v in values)
    pad = margin * max(hi - lo, 1e-6)
    ax.set_ylim(lo - pad, hi + pad)


def controls(runs: list[Run], path: Path) -> Path:
    """Fig. 1h: each surface's position (solid) against the law's command (dashed), absolute, in its
    units (:func:`surface_panels`), with the surface's limits; a diverged run's axes cover the positions
    and limits, its commands may leave them.
    Runs written before the summary held the trim deflections show the commands from trim alone."""
    fig, axes = plt.subplots(3, 1, figsize=FIGSIZE, sharex=True)
    for j, (ax, (command, position, ylabel, scale)) in enumerate(zip(axes, surface_panels(runs[0]))):
        flown = []
        for run in runs:
            trim = run.summary.get("trim_u_deg")
            if trim is None or position not in run.columns:
                ax.plot(run.t, run[command], label=f"{run.label}: command from trim")
            else:
                line, = ax.plot(run.t, run[position], label=f"{run.label}: position")
                ax.plot(run.t, run[command] + trim[j] * scale, "--", color=line.get_color(), lw=1,
                        label=f"{run.label}: law's command")
                flown.append(run[position])
            _diverged_mark(ax, run)
        limit = runs[0].summary.get("surface_limit_deg")
        if limit is not None:
            lower, upper = limit[j][0] * scale, limit[j][1] * scale
            ax.axhline(upper, color="k", lw=0.8, ls="-.", label=f"limits {lower:g}, {upper:g}")
            ax.axhline(lower, color="k", lw=0.8, ls="-.")
            flown.append(np.array([lower, upper]))
        if flown and any(r.summary.get("diverged") for r in runs):
            _flown_limits(ax, flown)
        ax.set_ylabel(ylabel.replace(" from trim", ""))
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=7)
    axes[-1].set_xlabel("t (s)")
    title = "Surface positions and the law's commands"
    return _finish(fig, path, f"{title}: {runs[0].title}" if len(runs) == 1 else title)


def estimates(run: Run, path: Path) -> Path:
    """Fig. 1i-j / 3c: the estimates of wp, wq, wr, w1 and wu, each over its identified value (1 is the
    identified value: every curve on one scale), the values in the legend; without a readable
    identified set, the estimates themselves."""
    truth = run.truth()
    groups = (("wp", WP_NAMES), ("wq", WQ_NAMES), ("wr", WR_NAMES), ("w1", W1_NAMES), ("wu", WU_NAMES))
    fig, axes = plt.subplots(len(groups), 1, figsize=(FIGSIZE[0], 11.0), sharex=True)
    for ax, (group, names) in zip(axes, groups):
        for name in names:
            if truth is None:
                ax.plot(run.t, run[f"{name}_hat"], lw=1.2, label=name)
                continue
            value = truth.value(name)
            # an identified zero has no ratio: its estimate is drawn as it is
            ax.plot(run.t, run[f"{name}_hat"] / (value or 1.0), lw=1.2,
                    label=f"{name} (identified {value:.4g})" if value else f"{name} (identified 0: absolute)")
        if truth is not None:
            ax.axhline(1.0, color="k", ls="--", lw=0.8, label="identified value")
        _diverged_mark(ax, run)
        ax.set_ylabel(f"{group} / identified" if truth is not None else f"{group} estimates")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="center left", bbox_to_anchor=(1.0, 0.5), fontsize=7)
    axes[-1].set_xlabel("t (s)")
    note = ", over the identified values" if truth is not None else ""
    return _finish(fig, path, f"Parameter estimates{note}: {run.title}")


def figure_set(run_dir: str | Path, out_dir: str | Path | None = None) -> list[Path]:
    """The paper's figure set of one run, written as PNG files into ``out_dir`` (default the run's)."""
    run = Run(run_dir)
    out = Path(out_dir or run_dir)
    out.mkdir(parents=True, exist_ok=True)
    drawn = [roll_rate([run], out / "roll_rate.png"), outputs([run], out / "outputs.png"),
             errors([run], out / "errors.png"), controls([run], out / "controls.png"),
             estimates(run, out / "estimates.png")]
    assert tuple(p.name for p in drawn) == FIGURE_NAMES
    return drawn


def overlay_set(run_dirs, out_dir: str | Path) -> list[Path]:
    """Several runs of the same output set overlaid: outputs, errors, controls, roll rate."""
    runs = [Run(d) for d in run_dirs]
    sets = {tuple(r.outputs) for r in runs}
    if len(sets) > 1:
        raise InputError("runs to overlay must share their output set, got " + ", ".join("-".join(s) for s in sets))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return [roll_rate(runs, out / "overlay_roll_rate.png"), outputs(runs, out / "overlay_outputs.png"),
            errors(runs, out / "overlay_errors.png"), controls(runs, out / "overlay_controls.png")]


def difference(run_a: str | Path, run_b: str | Path, path: Path) -> Path:
    """The difference of two runs (a - b) in the states the law flies: p, outputs, and the controls."""
    a, b = Run(run_a), Run(run_b)
    n = min(len(a.t), len(b.t))
    t = a.t[:n]
    fig, axes = plt.subplots(3, 1, figsize=FIGSIZE, sharex=True)
    axes[0].plot(t, a["p_deg_s"][:n] - b["p_deg_s"][:n], label="p (deg/s)")
    for name in a.outputs:
        axes[1].plot(t, a[f"{name}_deg"][:n] - b[f"{name}_deg"][:n], label=f"{name} (deg)")
    for command, _, ylabel, _ in surface_panels(a):
        axes[2].plot(t, a[command][:n] - b[command][:n], label=ylabel.split(" ", 1)[1])
    for ax, what in zip(axes, ("roll rate", "outputs", "deflections")):
        ax.set_ylabel(f"{what}, difference")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=7)
    axes[-1].set_xlabel("t (s)")
    return _finish(fig, path, f"{a.summary['plant']} minus {b.summary['plant']}: {a.summary['aircraft']} at "
                              f"{a.summary['fc']}, {a.summary['maneuver']}")


def open_loop(csv_path: str | Path, path: Path, title: str) -> Path:
    """JSBSim's states against the surrogate's replay of JSBSim's deflections (``compare --open-loop``)."""
    with open(csv_path, newline="") as f:
        rows = list(csv.reader(f))
    data = np.array(rows[1:], dtype=float)
    columns = {name: data[:, i] for i, name in enumerate(rows[0])}
    names = [c[len("jsbsim_"):] for c in rows[0] if c.startswith("jsbsim_")]
    fig, axes = plt.subplots(len(names), 1, figsize=(FIGSIZE[0], 11.0), sharex=True)
    for ax, name in zip(axes, names):
        ax.plot(columns["t"], columns[f"jsbsim_{name}"], label="JSBSim")
        ax.plot(columns["t"], columns[f"surrogate_{name}"], "--", label="surrogate, JSBSim's deflections")
        ax.set_ylabel(f"{name} ({'deg/s' if name in 'pqr' else 'deg'})")
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="best", fontsize=7)
    axes[-1].set_xlabel("t (s)")
    return _finish(fig, path, title)



def campaign(results: dict, path: Path, title: str) -> Path:
    """A campaign's largest tracking errors: one histogram an output (alpha and theta apart) over the
    cases flown to the end; ``results`` the results table by column (:mod:`jsbadapt.results_table`)."""
    names = [n for n in ("phi", "alpha", "theta", "beta")
             if any(v is not None and d is False for v, d in zip(results[f"e_max_{n}_deg"], results["diverged"]))]
    if not names:
        raise InputError("no case of the campaign was flown to its end: nothing to draw")
    fig, axes = plt.subplots(len(names), 1, figsize=(FIGSIZE[0], 2.4 * len(names)))
    for ax, name in zip(np.atleast_1d(axes), names):
        vals = [v for v, d in zip(results[f"e_max_{name}_deg"], results["diverged"]) if v is not None and d is False]
        ax.hist(vals, bins=min(30, max(5, len(vals) // 3)), label=f"{len(vals)} cases")
        ax.set(xlabel=f"e_max {name} (deg)", ylabel="cases")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=7)
    return _finish(fig, path, title)


def identification(params: params_mod.ParameterSet, path: Path, title: str, poorly_excited: float) -> Path:
    """An identification's relative standard error of each parameter (log scale), the bound above which
    a parameter counts as poorly excited drawn."""
    from .params import PLANT_ONLY_NAMES, W2_NAMES
    names = W1_NAMES + W2_NAMES + WU_NAMES + PLANT_ONLY_NAMES
    errors = [params.identification["rel_std_error"][n] for n in names]
    fig, ax = plt.subplots(figsize=(FIGSIZE[0], 4.5))
    ax.bar(range(len(names)), errors)
    ax.axhline(poorly_excited, color="r", ls="--", lw=1, label=f"poorly excited above {poorly_excited:g}")
    ax.set_xticks(range(len(names)), names, rotation=90, fontsize=7)
    ax.set(yscale="log", ylabel="relative standard error")
    ax.grid(True, alpha=0.3, axis="y")
    ax.legend(loc="best", fontsize=7)
    return _finish(fig, path, title)
