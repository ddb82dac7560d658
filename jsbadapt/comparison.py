"""``jsbadapt compare``: the same law on JSBSim and on the surrogate, and how far apart they fly.

Both plants are flown the same way (the law sampled at the loop rate, u held over each step),
with the same gains and initial estimates; the surrogate is the aircraft's identified set at the
flight condition. ``open_loop`` instead replays JSBSim's recorded deflections through the
surrogate, so that the model error is seen apart from the law's reaction to it.
"""

from __future__ import annotations

import csv
import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from . import acmi as acmi_mod, params as params_mod
from .aircraft import load_aircraft
from .files import json_text
from .case import Case, conditions, law_for
from .record import ESTIMATE_NAMES, STATE_NAMES, RunResult, surface_columns, write_run
from .runner import fly
from .surrogate import SurrogatePlant

ANGLE = {"p", "q", "r", "alpha", "beta", "phi", "theta"}


def _stats(t: np.ndarray, a: np.ndarray, b: np.ndarray, scale: float) -> dict:
    d = (a - b) * scale
    i = int(np.argmax(np.abs(d)))
    return {"max": float(abs(d[i])), "rms": float(np.sqrt(np.mean(d ** 2))), "t_max_s": float(t[i])}


def differences(a: RunResult, b: RunResult) -> dict:
    """Max and RMS difference (deg, deg/s, a normalised surface's units, or the estimate's unit) and
    the time of the max, for every state, output, control and estimate, over the time both runs cover."""
    n = min(len(a.t), len(b.t))
    t = a.t[:n]
    deg = math.degrees(1.0)
    out = {"states": {}, "outputs": {}, "controls": {}, "estimates": {}}
    for i, name in enumerate(STATE_NAMES):
        out["states"][name + ("_deg_s" if name in "pqr" else "_deg")] = _stats(t, a.x[:n, i], b.x[:n, i], deg)
    for i, name in enumerate(a.outputs.labels):
        out["outputs"][f"e_{name}_deg"] = _stats(t, a.e[:n, i], b.e[:n, i], deg)
    for i, (name, unit) in enumerate(zip(surface_columns(a.surface_units)[0], a.surface_units)):
        out["controls"][name] = _stats(t, a.u[:n, i], b.u[:n, i], deg if unit == "rad" else 1.0)
    for i, name in enumerate(ESTIMATE_NAMES):
        out["estimates"][f"{name}_hat"] = _stats(t, a.xi[:n, 3 + i], b.xi[:n, 3 + i], 1.0)
    pa, pb = np.degrees(np.abs(a.x[:n, 0]).max()), np.degrees(np.abs(b.x[:n, 0]).max())
    out["p_max_deg_s"] = {"jsbsim": float(pa), "surrogate": float(pb), "rel_diff": float(abs(pa - pb) / max(pb, 1e-12))}
    out["compared_s"] = float(t[-1]) if n else 0.0
    return out


def replay(result: RunResult, truth: params_mod.ParameterSet) -> np.ndarray:
    """The surrogate's states (n, 7) under JSBSim's recorded deflections (from trim), held over each step."""
    plant = SurrogatePlant(truth)
    x = [plant.reset()]
    u = result.surfaces - plant.trim_u
    for n in range(len(result.t) - 1):
        plant.apply(u[n])
        plant.advance(result.dt_s)
        x.append(plant.state())
    return np.array(x)


# everything compare writes into its folder
OUTPUTS = ("compare.json", "jsbsim", "surrogate", "open_loop.csv", "open_loop.png", "overlay_roll_rate.png",
           "overlay_outputs.png", "overlay_errors.png", "overlay_controls.png", "difference.png")
PLANT_FIGURES = ("e_max_deg", "u_max_deg", "p_max_deg_s", "diverged", "diverged_at_s", "reason")


def divergences(report: dict) -> list[str]:
    """One phrase for each plant that diverged, in the order flown."""
    return [f"{plant} diverged at t = {report[plant]['diverged_at_s']:.3f} s: {report[plant]['reason']}"
            for plant in ("jsbsim", "surrogate") if report.get(plant, {}).get("diverged")]


def compare(case: Case, out_dir: str | Path, open_loop: bool = False, plots: bool = True, acmi: bool = False) -> dict:
    """Fly ``case`` on both plants (or replay it), write both runs and ``compare.json``; return it.
    ``acmi``: each run flown under the law also as a Tacview file, ``flight.acmi`` in its folder (one
    file a plant: the surrogate's track is dead-reckoned from 0 N 0 E, JSBSim's is where JSBSim flew)."""
    out = Path(out_dir)
    if case.law is None:        # both plants fly the law JSBSim flies by default
        case = replace(case, law=law_for(case.aircraft, case.command_filter, rate_hz=case.rate_hz, plant="jsbsim",
                                         initial_estimates=case.initial_estimates, oracle=case.oracle))
    js_result, js_summary = fly(replace(case, plant="jsbsim"))
    write_run(out / "jsbsim", js_result, js_summary)
    ac = load_aircraft(case.aircraft)
    if acmi:
        acmi_mod.write_run(out / "jsbsim" / acmi_mod.RUN_FILE, js_result, js_summary, ac, js_summary["fc"])
    report = {"aircraft": js_summary["aircraft"], "fc": js_summary["fc"], "maneuver": js_summary["maneuver"],
              "rate_hz": case.rate_hz, "initial_wu_fraction": js_summary["initial_wu_fraction"],
              "mode": "open-loop" if open_loop else "closed-loop", "adaptation": case.law.adaptation,
              "conditions": conditions(case, js_summary.get("turbulence_height_ft")),
              "jsbsim": {k: js_summary.get(k) for k in PLANT_FIGURES}}
    if open_loop:
        truth = params_mod.load(case.params or ac.params_path(js_summary["fc"]))
        xs = replay(js_result, truth)
        t = js_result.t
        deg = math.degrees(1.0)
        report["states"] = {name + ("_deg_s" if name in "pqr" else "_deg"): _stats(t, js_result.x[:, i], xs[:, i], deg)
                            for i, name in enumerate(STATE_NAMES)}
        with open(out / "open_loop.csv", "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["t"] + [f"jsbsim_{n}" for n in STATE_NAMES] + [f"surrogate_{n}" for n in STATE_NAMES])
            for row in np.column_stack([t, np.degrees(js_result.x), np.degrees(xs)])[::10]:
                w.writerow([f"{v:.8g}" for v in row])
        if plots:
            from .plots import open_loop as open_loop_figure
            open_loop_figure(out / "open_loop.csv", out / "open_loop.png",
                             f"Open loop: JSBSim's deflections through the surrogate, {report['maneuver']} at {report['fc']}")
    else:
        # the surrogate flies undisturbed: what turbulence and gusts do is part of the difference
        sg_result, sg_summary = fly(replace(case, plant="surrogate", sampled=True, turbulence=None,
                                            wind_ned_fps=(0.0, 0.0, 0.0), gust_fps=0.0, fdm_rate_hz=None,
                                            initial_wu_fraction=js_summary["initial_wu_fraction"]))
        write_run(out / "surrogate", sg_result, sg_summary)
        if acmi:
            acmi_mod.write_run(out / "surrogate" / acmi_mod.RUN_FILE, sg_result, sg_summary, ac, sg_summary["fc"])
        report["surrogate"] = {k: sg_summary.get(k) for k in PLANT_FIGURES}
        report.update(differences(js_result, sg_result))
        if plots:
            from .plots import difference, overlay_set
            overlay_set([out / "jsbsim", out / "surrogate"], out)
            difference(out / "jsbsim", out / "surrogate", out / "difference.png")
    (out / "compare.json").write_text(json_text(report))
    return report


def headline(report: dict) -> str:
    """The rows a user looks at first."""
    fraction = report["initial_wu_fraction"]       # None: the oracle's start
    start = "the identified set (oracle)" if fraction is None else f"wuh(0) = {fraction:g} x FC1 wu"
    law = {"ls": "least-squares adaptation", "lyapunov": "the paper's adaptation"}.get(report.get("adaptation"))
    said = ", ".join(w for w in (report["mode"], f"{report['rate_hz']:g} Hz", start, law, report.get("conditions")) if w)
    lines = [f"{report['maneuver']} on {report['aircraft']} at {report['fc']}: JSBSim minus surrogate ({said})"]
    lines.append(f"{'':<14} {'max':>10} {'rms':>10} {'at t (s)':>9}")
    for name, st in report["states"].items():
        lines.append(f"{name:<14} {st['max']:10.4f} {st['rms']:10.4f} {st['t_max_s']:9.3f}")
    for name, st in report.get("controls", {}).items():
        lines.append(f"{name:<14} {st['max']:10.4f} {st['rms']:10.4f} {st['t_max_s']:9.3f}")
    if "p_max_deg_s" in report:
        p = report["p_max_deg_s"]
        lines.append(f"p_max: JSBSim {p['jsbsim']:.1f} deg/s, surrogate {p['surrogate']:.1f} deg/s "
                     f"({p['rel_diff']:.2%} apart)")
    return "\n".join(lines + divergences(report))
