"""The ``jsbadapt`` command: ``fly`` and ``identify``.

Exit codes: 0 done, 1 the run diverged, 2 bad input (one line on stderr, never a traceback).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tomllib
from dataclasses import fields
from pathlib import Path

import numpy as np

from . import __version__
from .errors import InputError

PAPER_WU_FRACTION = 0.1
JSBSIM_WU_FRACTION = 0.5
LAW_KEYS = {"c11", "c22", "K0", "L1", "L2", "L3", "singular_tol", "initial_wu_fraction", "initial_estimates"}


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:       # one line, exit 2
        self.exit(2, f"{self.prog}: error: {message}\n")


def _positive(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(v) or v <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive finite number, got {text}")
    return v


def _fraction(text: str) -> float:
    v = _positive(text)
    if v > 10:
        raise argparse.ArgumentTypeError(f"an initial fraction of the true wu, got {text}")
    return v


def _gain_list(text: str) -> list[float]:
    try:
        vals = [float(t) for t in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"a number or comma-separated numbers, got {text!r}") from None
    if not all(math.isfinite(v) and v > 0 for v in vals):
        raise argparse.ArgumentTypeError(f"gains must be positive and finite, got {text}")
    return vals


def _law_file(path: str) -> dict:
    try:
        data = tomllib.loads(Path(path).read_text())
    except OSError as exc:
        raise InputError(f"cannot read law file {path}: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: malformed TOML: {exc}") from None
    unknown = [k for k in data if k not in LAW_KEYS]
    if unknown:
        raise InputError(f"{path}: unknown key {unknown[0]!r} (known: {', '.join(sorted(LAW_KEYS))})")
    return data


def _law_config(args, file_data: dict):
    from .law import LawConfig
    kw = {}
    for f in fields(LawConfig):
        if f.name in file_data:
            kw[f.name] = file_data[f.name]
        cli = getattr(args, f.name, None)
        if cli is not None:
            kw[f.name] = cli if not isinstance(cli, list) else (cli[0] if len(cli) == 1 else cli)
    if args.no_adapt:
        kw["adapt"] = False
    try:
        return LawConfig(**kw)
    except TypeError as exc:
        raise InputError(f"bad law option: {exc}") from None


def _initial_state(args, file_data: dict, wu_reference: np.ndarray, default_fraction: float):
    from .law import W1H, W2H, WUH, initial_state
    from .params import W1_NAMES, W2_NAMES, WU_NAMES
    fraction = args.initial_wu_fraction if args.initial_wu_fraction is not None else \
        file_data.get("initial_wu_fraction", default_fraction)
    if isinstance(fraction, bool) or not isinstance(fraction, (int, float)) or not math.isfinite(fraction) or fraction <= 0:
        raise InputError(f"initial_wu_fraction must be a positive number, got {fraction!r}")
    xi0 = initial_state(wu_reference, float(fraction))
    given = file_data.get("initial_estimates", {})
    slots = {n: (W1H, i) for i, n in enumerate(W1_NAMES)} | {n: (W2H, i) for i, n in enumerate(W2_NAMES)} | \
            {n: (WUH, i) for i, n in enumerate(WU_NAMES)}
    for name, value in given.items():
        if name not in slots:
            raise InputError(f"[initial_estimates]: unknown parameter {name!r}")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise InputError(f"[initial_estimates] {name} must be a finite number, got {value!r}")
        sl, i = slots[name]
        xi0[sl.start + i] = value
    return xi0, float(fraction)


def cmd_fly(args) -> int:
    from . import maneuvers, metrics, params as params_mod
    from .aircraft import load_aircraft
    from .runner import RunOptions, simulate
    from .surrogate import SurrogatePlant

    maneuver = maneuvers.load(args.maneuver)
    if args.duration is not None:
        maneuver = maneuver.with_duration(args.duration)
    ac = load_aircraft(args.aircraft)
    fc = args.fc or maneuver.fc or "FC1"
    ac.flight_condition(fc)
    # the surrogate's truth is the set at --fc; wuh(0) is a fraction of the FC1 set's wu (the paper's)
    if args.params:
        reference = params_mod.load(args.params)
    else:
        ref_fc = "FC1" if "FC1" in ac.flight_conditions else fc
        reference = params_mod.load(ac.params_path(ref_fc))
    law_data = _law_file(args.law) if args.law else {}
    cfg = _law_config(args, law_data)
    default_fraction = JSBSIM_WU_FRACTION if args.plant == "jsbsim" else PAPER_WU_FRACTION
    xi0, fraction = _initial_state(args, law_data, reference.wu, default_fraction)
    rate = args.rate or 1000.0

    if args.plant == "surrogate":
        true_params = reference if args.params else params_mod.load(ac.params_path(fc))
        plant = SurrogatePlant(true_params)
        w_true = true_params.w
    else:
        from .jsbsim_plant import JSBSimPlant
        plant = JSBSimPlant(ac, fc, rate, autothrottle=not args.no_autothrottle)
        w_true = None
    result = simulate(plant, maneuver, RunOptions(xi0=xi0, law=cfg, rate_hz=rate, w_true=w_true))

    extra = {"aircraft": ac.name, "fc": fc, "params": str(args.params or ac.params_path(fc)),
             "initial_wu_fraction": fraction,
             "initial_wu_reference": "the --params file" if args.params else f"{ac.name} FC1",
             "adapt": cfg.adapt, "reference": maneuver.reference}
    if args.plant == "jsbsim":
        extra["autothrottle"] = not args.no_autothrottle
        extra["saturation"] = metrics.saturation(result.surfaces, result.dt_s, plant.limits_rad,
                                                 plant.rate_limits_rad_s)
    summary = metrics.summary(result, **extra)
    out = Path(args.out or Path("runs") / f"{maneuver.name}-{args.plant}-{fc}")
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    result.write_timeseries(out / "timeseries.csv", every=max(1, int(round(rate / args.record_hz))))

    print(f"{maneuver.name} on {args.plant} {ac.name} at {fc}, {maneuver.outputs}, {rate:g} Hz, "
          f"wuh(0) = {fraction:g} x {extra['initial_wu_reference']} wu"
          + (" (the JSBSim default; the paper's is 0.1)" if args.plant == "jsbsim" and args.initial_wu_fraction is None
             and "initial_wu_fraction" not in law_data else ""))
    print(metrics.table(summary, maneuver.reference))
    print(f"wrote {out}/summary.json, {out}/timeseries.csv")
    if result.diverged:
        print(f"jsbadapt: diverged at t = {result.diverged_at_s:.3f} s: {result.reason}", file=sys.stderr)
        return 1
    return 0


def cmd_identify(args) -> int:
    from . import params as params_mod
    from .aircraft import load_aircraft
    from .identify import JSBSimEvaluator, identify
    from .params import PLANT_ONLY_NAMES, W1_NAMES, W2_NAMES, WU_NAMES

    if args.samples < 100:
        raise InputError(f"--samples must be at least 100, got {args.samples}")
    ac = load_aircraft(args.aircraft)
    ps = identify(JSBSimEvaluator(ac, args.fc), args.samples, args.seed)
    out = Path(args.out or f"{ac.name}-{args.fc}.toml")
    header = (f"Eq. 28 parameters of {ac.name} at {args.fc}, identified from JSBSim by\n"
              f"  jsbadapt identify --aircraft {args.aircraft} --fc {args.fc} --samples {args.samples} "
              f"--seed {args.seed} --out {out}\n"
              f"[trim] holds the deflections at trim: the model's u is measured from them.")
    params_mod.save(ps, out, header)
    q = ps.identification
    print(f"{ac.name} {args.fc}: trimmed at V {ps.fc.V_fps:.1f} ft/s, alpha0 {ps.fc.alpha0_deg:.3f} deg, "
          f"{args.samples} sampled states")
    print(f"{'equation':<10} {'R^2':>8} {'rel RMS residual':>17}")
    for eq, v in q["equations"].items():
        print(f"{eq:<10} {v['R2']:8.4f} {v['rel_rms_residual']:17.4f}")
    print(f"{'parameter':<16} {'value':>11} {'rel std err':>12}")
    for name in W1_NAMES + W2_NAMES + WU_NAMES + PLANT_ONLY_NAMES:
        rse = q["rel_std_error"][name]
        flag = "  poorly excited" if rse > 0.1 else ""
        print(f"{name:<16} {ps.value(name):11.5g} {rse:12.3g}{flag}")
    print(f"wrote {out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="jsbadapt", description="Adaptive backstepping flight control on JSBSim aircraft.")
    p.add_argument("--version", action="version", version=f"jsbadapt {__version__}")
    sub = p.add_subparsers(dest="command", parser_class=_Parser)

    fly = sub.add_parser("fly", help="fly a maneuver under the adaptive law")
    fly.add_argument("--plant", choices=("jsbsim", "surrogate"), default="jsbsim")
    fly.add_argument("--aircraft", default="f16")
    fly.add_argument("--fc", help="flight condition (default: the maneuver's, else FC1)")
    fly.add_argument("--maneuver", default="f16-fig1", help="a built-in name or a maneuver .toml file")
    fly.add_argument("--params", help="surrogate parameter file (default: the aircraft's set at --fc)")
    fly.add_argument("--rate", type=_positive, help="loop rate, Hz (default 1000)")
    fly.add_argument("--initial-wu-fraction", type=_fraction,
                     help=f"wuh(0) as a fraction of the FC1 wu (default {JSBSIM_WU_FRACTION} on jsbsim, "
                          f"{PAPER_WU_FRACTION} (the paper's) on surrogate)")
    fly.add_argument("--duration", type=_positive, help="override the maneuver's duration, s")
    fly.add_argument("--out", help="output directory (default runs/<maneuver>-<plant>-<fc>)")
    fly.add_argument("--no-plots", action="store_true", help="write no figures")
    fly.add_argument("--law", help="TOML file of gains and initial estimates (keys: " + ", ".join(sorted(LAW_KEYS)) + ")")
    fly.add_argument("--c11", type=_positive)
    fly.add_argument("--c22", type=_positive)
    for g in ("K0", "L1", "L2", "L3"):
        fly.add_argument(f"--{g}", type=_gain_list, help=f"{g} diagonal: one value or a comma list")
    fly.add_argument("--no-adapt", action="store_true", help="freeze the estimates at their initial values")
    fly.add_argument("--no-autothrottle", action="store_true", help="jsbsim: fly without the speed hold")
    fly.add_argument("--record-hz", type=_positive, default=100.0, help="timeseries.csv sample rate (default 100)")
    fly.set_defaults(func=cmd_fly)

    ident = sub.add_parser("identify", help="identify the Eq. 28 parameters of an aircraft from JSBSim")
    ident.add_argument("--aircraft", default="f16")
    ident.add_argument("--fc", default="FC1")
    ident.add_argument("--samples", type=int, default=3000)
    ident.add_argument("--seed", type=int, default=0)
    ident.add_argument("--out", help="parameter file to write (default <aircraft>-<fc>.toml)")
    ident.set_defaults(func=cmd_identify)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:        # --help, --version, or a usage error already reported
        return int(exc.code or 0)
    if args.command is None:
        parser.print_help()
        return 2
    try:
        return args.func(args)
    except InputError as exc:
        print(f"jsbadapt: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("jsbadapt: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:   # a bug, not bad input: one line, the traceback on request
        if os.environ.get("JSBADAPT_DEBUG"):
            raise
        print(f"jsbadapt: internal error: {type(exc).__name__}: {exc} (set JSBADAPT_DEBUG=1 for the traceback)",
              file=sys.stderr)
        return 3


if __name__ == "__main__":
    sys.exit(main())
