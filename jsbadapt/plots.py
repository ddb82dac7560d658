"""Figures of a run, in the paper's manner, drawn headless (matplotlib's Agg backend).

Every function reads run directories (``summary.json`` + ``timeseries.csv``), so figures can
be made again, or compared, long after the runs.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from . import params as params_mod  # noqa: E402
from .errors import InputError  # noqa: E402
from .params import W1_NAMES, WP_NAMES, WQ_NAMES, WR_NAMES, WU_NAMES  # noqa: E402

FIGSIZE = (9.0, 6.5)
DPI = 100
SURFACES = (("da", "aileron"), ("dr", "rudder"), ("de", "elevator"))


class Run:
    """A run directory: its summary and time series (columns by header name)."""

    def __init__(self, directory: str | Path) -> None:
        self.dir = Path(directory)
        try:
            self.summary = json.loads((self.dir / "summary.json").read_text())
            with open(self.dir / "timeseries.csv", newline="") as f:
                rows = list(csv.reader(f))
        except (OSError, json.JSONDecodeError) as exc:
            raise InputError(f"{self.dir} is not a run directory (summary.json, timeseries.csv): {exc}") from None
        if len(rows) < 2:
            raise InputError(f"{self.dir}/timeseries.csv holds no samples")
        data = np.array(rows[1:], dtype=float)
        self.columns = {name: data[:, i] for i, name in enumerate(rows[0])}
        self.outputs = self.summary["outputs"]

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
    if run.summary.get("diverged"):
        ax.axvline(run.summary["diverged_at_s"], color="r", ls=":", lw=1)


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


def outputs(runs: list[Run], path: Path) -> Path:
    """Fig. 1b-d / 3a: each output against its command."""
    names = runs[0].outputs
    fig, axes = plt.subplots(3, 1, figsize=FIGSIZE, sharex=True)
    for ax, name in zip(axes, names):
        for i, run in enumerate(runs):
            line, = ax.plot(run.t, run[f"{name}_deg"], label=f"{name} {run.label}")
            if i == 0:
                ax.plot(run.t, run[f"{name}_c_deg"], "k--", lw=1, label=f"{name}_c (command)")
            _diverged_mark(ax, run)
        ax.set_ylabel(f"{name} (deg)")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=7)
    axes[-1].set_xlabel("t (s)")
    return _finish(fig, path, f"Outputs and commands: {runs[0].title}" if len(runs) == 1 else "Outputs and commands")


def errors(runs: list[Run], path: Path) -> Path:
    """Fig. 1e-g / 2 / 3b: tracking errors."""
    names = runs[0].outputs
    fig, axes = plt.subplots(3, 1, figsize=FIGSIZE, sharex=True)
    for ax, name in zip(axes, names):
        for run in runs:
            ax.plot(run.t, run[f"e_{name}_deg"], label=run.label)
            _diverged_mark(ax, run)
        ax.set_ylabel(f"e_{name} (deg)")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=7)
    axes[-1].set_xlabel("t (s)")
    return _finish(fig, path, f"Tracking errors: {runs[0].title}" if len(runs) == 1 else "Tracking errors")


def controls(runs: list[Run], path: Path) -> Path:
    """Fig. 1h: the law's deflections (from trim)."""
    fig, axes = plt.subplots(3, 1, figsize=FIGSIZE, sharex=True)
    for ax, (short, long) in zip(axes, SURFACES):
        for run in runs:
            ax.plot(run.t, run[f"{short}_deg"], label=run.label)
            _diverged_mark(ax, run)
        ax.set_ylabel(f"{long} {short} (deg)")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=7)
    axes[-1].set_xlabel("t (s)")
    return _finish(fig, path, f"Control deflections from trim: {runs[0].title}" if len(runs) == 1
                   else "Control deflections from trim")


def estimates(run: Run, path: Path) -> Path:
    """Fig. 1i-j / 3c: the estimates of wp, wq, wr, w1 and wu (solid) against the identified values (dashed)."""
    truth = run.truth()
    groups = (("wp", WP_NAMES), ("wq", WQ_NAMES), ("wr", WR_NAMES), ("w1", W1_NAMES), ("wu", WU_NAMES))
    fig, axes = plt.subplots(len(groups), 1, figsize=(FIGSIZE[0], 11.0), sharex=True)
    for ax, (group, names) in zip(axes, groups):
        for name in names:
            line, = ax.plot(run.t, run[f"{name}_hat"], lw=1.2, label=name)
            if truth is not None:
                ax.axhline(truth.value(name), color=line.get_color(), ls="--", lw=0.8)
        _diverged_mark(ax, run)
        ax.set_ylabel(f"{group} estimates")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="center left", bbox_to_anchor=(1.0, 0.5), fontsize=7)
    axes[-1].set_xlabel("t (s)")
    note = " (dashed: identified values)" if truth is not None else ""
    return _finish(fig, path, f"Parameter estimates{note}: {run.title}")


def figure_set(run_dir: str | Path, out_dir: str | Path | None = None) -> list[Path]:
    """The paper's figure set of one run, written as PNG files into ``out_dir`` (default the run's)."""
    run = Run(run_dir)
    out = Path(out_dir or run_dir)
    out.mkdir(parents=True, exist_ok=True)
    return [roll_rate([run], out / "roll_rate.png"), outputs([run], out / "outputs.png"),
            errors([run], out / "errors.png"), controls([run], out / "controls.png"),
            estimates(run, out / "estimates.png")]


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
    for short, long in SURFACES:
        axes[2].plot(t, a[f"{short}_deg"][:n] - b[f"{short}_deg"][:n], label=f"{long} (deg)")
    for ax, what in zip(axes, ("roll rate", "outputs", "deflections")):
        ax.set_ylabel(f"{what}, difference")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=7)
    axes[-1].set_xlabel("t (s)")
    return _finish(fig, path, f"{a.summary['plant']} minus {b.summary['plant']}: {a.summary['aircraft']} at "
                              f"{a.summary['fc']}, {a.summary['maneuver']}")
