"""The ``jsbadapt`` command, a thin layer over :mod:`jsbadapt.api` (``fly``, ``identify``, ``batch``,
``compare``) and the other tools (``plot``, ``report``, ``make-aircraft``, ``list``, ``margins``, ``bench``).

Exit codes: 0 done, 1 the run diverged, 2 bad input (one line on stderr, never a traceback).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from . import __version__, api, files, options
from .errors import InputError
from .case import JSBSIM_WU_FRACTION, KNOWN_MODEL_P0, LAW_KEYS, PAPER_WU_FRACTION, conditions
from .make_aircraft import DEFAULT_IXX_SLUG_FT2, DEFAULT_WEIGHT_LBS
from .tuning import BUDGET_S

class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:       # one line, exit 2
        self.exit(2, f"{self.prog}: error: {message}\n")


def _checked(check):
    """An argparse type from an :mod:`jsbadapt.options` checker (its message, argparse's usage line)."""
    def convert(text: str):
        try:
            return check(text)
        except InputError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
    convert.__name__ = check.__name__
    return convert


_positive, _gain_list, _wind, _numbers, _noise, _host_port = map(_checked, (
    options.positive, options.gain_list, options.ned, options.numbers, options.noise, options.host_port))


def _disturbance_options(p) -> None:
    p.add_argument("--turbulence", choices=("light", "moderate", "severe"),
                   help="jsbsim: MIL-F-8785C turbulence (JSBSim's Dryden model)")
    p.add_argument("--turbulence-seed", type=int, help="the turbulence's random seed (default 0)")
    p.add_argument("--wind", type=_wind, default=[0.0, 0.0, 0.0], metavar="N,E,D",
                   help="jsbsim: steady wind, ft/s north, east, down")
    p.add_argument("--gust", type=float, default=0.0, metavar="FPS",
                   help="jsbsim: a 1-cosine gust (JSBSim's own) of this magnitude, ft/s")
    p.add_argument("--gust-direction", type=_wind, metavar="N,E,D",
                   help="the gust's direction, north, east, down (normalised; default 0,1,0: lateral)")
    p.add_argument("--gust-start", type=float, metavar="S", help="the gust's start, s (default 1)")
    p.add_argument("--gust-durations", type=_numbers, metavar="RISE,STEADY,FALL",
                   help="the gust's rise, steady and fall times, s (default 0.5,0,0.5)")
    p.add_argument("--fdm-rate", type=_positive, metavar="HZ",
                   help="jsbsim: the FDM's rate, a whole multiple of --rate (the law's command is held between "
                        "its samples); default 1000 Hz, or the next multiple of --rate above it")
    p.add_argument("--sensor-noise", type=_noise, metavar="SD",
                   help="white noise on the state the law measures: 1 or 7 standard deviations "
                        "(p, q, r deg/s; alpha, beta, phi, theta deg)")
    p.add_argument("--sensor-delay", type=float, default=0.0, metavar="S", help="delay of the measured state, s")
    p.add_argument("--sensor-seed", type=int, help="the sensor noise's random seed (default 0)")


def _disturbances(args) -> dict:
    """The API's keywords of the options :func:`_disturbance_options` adds."""
    return {"turbulence": args.turbulence, "turbulence_seed": args.turbulence_seed, "wind": args.wind,
            "gust": args.gust, "gust_direction": args.gust_direction, "gust_start": args.gust_start,
            "gust_durations": args.gust_durations, "fdm_rate": args.fdm_rate, "sensor_noise": args.sensor_noise,
            "sensor_delay": args.sensor_delay, "sensor_seed": args.sensor_seed}


def _compiling_note(command: str) -> None:
    """At a terminal, one line before the kernels compile: the first flight is silent for about 40 s."""
    from . import kernel_cache
    if sys.stderr.isatty() and kernel_cache.compiled() is False:
        print(f"jsbadapt {command}: compiling the law first (after an install or an update, about 40 s)",
              file=sys.stderr)


def cmd_fly(args) -> int:
    from .plots import FIGURE_NAMES
    _compiling_note("fly")
    flight = api.fly(plant=args.plant, aircraft=args.aircraft, fc=args.fc, maneuver=args.maneuver, params=args.params,
                     rate=args.rate, initial_wu_fraction=args.initial_wu_fraction, duration=args.duration,
                     law=args.law, c11=args.c11, c22=args.c22, K0=args.K0, L1=args.L1, L2=args.L2, L3=args.L3,
                     adapt=not args.no_adapt, projection=not args.no_projection, command_filter=args.command_filter,
                     adaptation=args.adaptation, design_noise_deg=args.design_noise_deg, sigma=args.sigma,
                     singular_tol=args.singular_tol, oracle=args.oracle, sampled=args.sampled,
                     surface_limits=args.surface_limits, autothrottle=not args.no_autothrottle,
                     flightgear=args.flightgear, realtime=args.realtime, out=args.out or True,
                     record_hz=args.record_hz, plots=not args.no_plots, acmi=args.acmi, **_disturbances(args))
    case, summary, out = flight.case, flight.summary, flight.dir
    default_note = " (the JSBSim default; the paper's is 0.1)" if case.plant == "jsbsim" and not case.command_filter and \
        case.law.adaptation != "ls" and case.initial_wu_fraction is None else ""
    start = ("the true parameters (--oracle)" if case.plant == "surrogate" else
             "the --params set (--oracle)" if case.params else "the identified set (--oracle)") if case.oracle else \
        f"wuh(0) = {summary['initial_wu_fraction']:g} x {summary['initial_wu_reference']} wu{default_note}"
    disturbed = conditions(case, summary.get("turbulence_height_ft"))
    given = [f"--{g}" for g in ("c11", "c22", "K0", "L1", "L2", "L3", "sigma") if getattr(args, g) is not None]
    print(f"{summary['maneuver']} on {case.plant} {summary['aircraft']} at {summary['fc']}, "
          f"{flight.result.outputs.name}, {case.rate_hz:g} Hz, {start}" + ("" if case.law.adapt else ", adaptation off")
          + (", command filtered" if case.command_filter else "")
          + (", least-squares adaptation" if case.law.adaptation == "ls" else "")
          + (f", law file {args.law}" if args.law else "")
          + (f", gains {', '.join(given)} given" if given else "") + (f"; {disturbed}" if disturbed else ""))
    print(flight.table())
    figures = [] if args.no_plots else FIGURE_NAMES
    print(f"wrote {out}/summary.json, {out}/timeseries.csv" + (f" and {len(figures)} figures" if figures else "")
          + (f"; {args.acmi}" if args.acmi else ""))
    if flight.diverged:
        print(f"jsbadapt: diverged at t = {flight.diverged_at_s:.3f} s: {flight.reason}", file=sys.stderr)
        return 1
    return 0


def cmd_identify(args) -> int:
    ident = api.identify(aircraft=args.aircraft, fc=args.fc, samples=args.samples, seed=args.seed,
                         out=args.out or True)
    print(ident.table())
    print(f"wrote {ident.path}")
    return 0


def cmd_plot(args) -> int:
    from .plots import FIGURE_NAMES, Run, figure_set
    for d in args.runs:        # every run readable before any figure is drawn
        Run(d)
    for d in args.runs:
        out = Path(args.out or d)
        with files.written_whole(out, FIGURE_NAMES) as tmp:
            figure_set(d, tmp)
        for name in FIGURE_NAMES:
            print(f"wrote {out / name}")
    return 0


def cmd_report(args) -> int:
    from .plots import Run
    from .report import table_rows, text_table, write_report
    runs = [Run(d) for d in args.runs]
    out = Path(args.out)
    with files.written_whole(out) as tmp:
        write_report(args.runs, tmp)
    print(text_table(*table_rows(runs)))
    print(f"wrote {out / 'report.html'}")
    return 0


def cmd_batch(args) -> int:
    campaign = api.batch(args.campaign, args.out, workers=args.workers, scheduler=args.scheduler,
                         progress=not args.no_progress)
    print(campaign.report())
    print("wrote " + ", ".join(f"{args.out}/{name}" for name in (*campaign.summary["files"], "summary.json")))
    return 0 if campaign.passed else 1


def cmd_compare(args) -> int:
    _compiling_note("compare")
    comparison = api.compare(aircraft=args.aircraft, fc=args.fc, maneuver=args.maneuver, params=args.params,
                             rate=args.rate, initial_wu_fraction=args.initial_wu_fraction, duration=args.duration,
                             autothrottle=not args.no_autothrottle, command_filter=args.command_filter,
                             surface_limits=args.surface_limits, adaptation=args.adaptation,
                             open_loop=args.open_loop, plots=not args.no_plots, acmi=args.acmi,
                             out=args.out or True, **_disturbances(args))
    print(comparison.headline())
    written = sorted(f"{e.name}/" if e.is_dir() else e.name for e in comparison.dir.iterdir() if e.name != "compare.json")
    print(f"wrote {comparison.dir}/compare.json and, beside it, {', '.join(written)}")
    if comparison.diverged:
        print("jsbadapt: " + "; ".join(comparison.diverged), file=sys.stderr)
        return 1
    return 0


def cmd_make_aircraft(args) -> int:
    from .make_aircraft import make_aircraft
    out = Path(args.dir)
    name = args.name or out.name
    with files.written_whole(out) as tmp:
        make_aircraft(args.params, tmp, name=name, weight_lbs=args.weight_lbs, ixx=args.ixx)
    print(f"wrote {out}/ (aircraft.toml, {name}.xml and its parameter set)")
    return 0


def cmd_onboard(args) -> int:
    api.onboard(args.model, out=args.out, name=args.name, fc=args.fc, samples=args.samples,
                rate_limits=args.rate_limits, tune_command_filter=args.tune_command_filter, progress=True)
    return 0


def cmd_list(args) -> int:
    from . import data_path
    from .aircraft import load_aircraft
    from .maneuvers import aircraft_maneuvers, load

    home = str(Path.home())

    def where(path: Path) -> str:
        text = str(path)
        return "~" + text[len(home):] if text.startswith(home + os.sep) else text

    def describe(kind: str, entry) -> str:
        try:
            if kind == "aircraft":
                # its own maneuvers (jsbadapt onboard's), which a flight of it finds by name first
                own = aircraft_maneuvers(entry.path)
                return "flight conditions " + ", ".join(load_aircraft(str(entry.path)).flight_conditions) + \
                    (f"; its maneuvers {', '.join(own)}" if own else "")
            m = load(str(entry.path))
            return f"{m.outputs}, {m.duration_s:g} s" + (f", {m.fc}" if m.fc else "")
        except InputError as exc:
            return f"unreadable: {exc}"

    for kind in data_path.KINDS:
        print(f"{kind} search path (first match wins):")
        if not os.environ.get(data_path.KINDS[kind]):
            print(f"  env      ${data_path.KINDS[kind]}  (unset)")
        for root in data_path.search_path(kind):
            state = "" if root.path.is_dir() else "  (absent)"
            print(f"  {root.origin:8s} {where(root.path)}{state}")
        found = data_path.entries(kind)
        print(f"{kind} found:" if found else f"{kind} found: none")
        for e in found:
            note = "shadowed by the one above" if e.shadowed else describe(kind, e)
            print(f"  {e.name:16s} {e.root.origin:8s} {note}")
    return 0


def cmd_margins(args) -> int:
    from . import params as params_mod
    from .aircraft import load_aircraft
    from .jsbsim_plant import fdm_rate_for
    from .margins import margins, table
    from .case import law_for
    ac = load_aircraft(args.aircraft)
    ac.flight_condition(args.fc)
    truth = params_mod.load(ac.params_path(args.fc))
    fdm = fdm_rate_for(args.rate, args.fdm_rate)
    cfg = law_for(ac.name, False, {"adaptation": args.adaptation}, adapt=False, rate_hz=args.rate)
    rows, pole = margins(truth, args.outputs, cfg, args.rate, int(round(fdm / args.rate)))
    gains = f"c11 {cfg.c11}, K0 {cfg.K0.tolist()}, c22 {cfg.c22}"
    print(f"{ac.name} {args.fc}, {args.outputs}, the law at {args.rate:g} Hz over JSBSim at {fdm:g} Hz, "
          f"{'the least-squares law' if args.adaptation == 'ls' else 'the paper'}'s gains ({gains}), estimates at the identified set")
    print("loop-at-a-time margins at each actuator (the other two loops closed; the classic need: 6 dB, 45 deg):")
    print(table(rows))
    print(f"all loops closed: largest pole |z| = {pole:.6f}" + (" (stable but for the zero dynamics)"
                                                              if pole < 1 + 1e-5 else " (unstable)"))
    return 0


def cmd_bench(args) -> int:
    from .bench import main as bench_main
    return bench_main()


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="jsbadapt", description="Adaptive backstepping flight control on JSBSim aircraft.")
    p.add_argument("--version", action="version", version=f"jsbadapt {__version__}")
    sub = p.add_subparsers(dest="command", parser_class=_Parser)

    fly = sub.add_parser("fly", help="fly a maneuver under the adaptive law",
                         epilog="Aircraft and maneuvers are found by name on a search path: "
                                "`jsbadapt list` shows it and what it finds.")
    fly.add_argument("--plant", choices=("jsbsim", "surrogate"), default="jsbsim",
                     help="the JSBSim FDM, or the Eq. 28 model identified from it (default jsbsim)")
    fly.add_argument("--aircraft", default="f16", help="an aircraft's name (jsbadapt list; default f16)")
    fly.add_argument("--fc", help="flight condition (default: the maneuver's, else FC1)")
    fly.add_argument("--maneuver", default="f16-fig1", help="a maneuver's name (jsbadapt list) or a .toml file")
    fly.add_argument("--params", help="surrogate parameter file (default: the aircraft's set at --fc)")
    fly.add_argument("--rate", type=_positive, default=1000.0, help="the law's sample rate, Hz (default 1000)")
    fly.add_argument("--initial-wu-fraction", type=_positive,
                     help=f"wuh(0) as a fraction of the FC1 wu (default {PAPER_WU_FRACTION}, the paper's; "
                          f"{JSBSIM_WU_FRACTION} for the paper's law, --adaptation lyapunov, on jsbsim)")
    fly.add_argument("--duration", type=_positive, help="override the maneuver's duration, s")
    fly.add_argument("--out", help="output directory (default: under runs/, the aircraft other than the F-16, "
                     "maneuver, plant and condition, then for any flight but the defaults' tags of what it sets "
                     "and a hash)")
    fly.add_argument("--no-plots", action="store_true", help="write no figures")
    fly.add_argument("--law", help="TOML file of gains and initial estimates (keys: " + ", ".join(sorted(LAW_KEYS)) + ")")
    fly.add_argument("--c11", type=_gain_list,
                     help="the paper's c11, the output loop's gain on s: one value or three (phi, alpha|theta, "
                          "beta); default: the least-squares law's rule from the control power and the rate "
                          "(summary.json's gains), 12.726 for the paper's law")
    fly.add_argument("--c22", type=_gain_list,
                     help="the paper's c22, the rate loop's gain on omega_t: one value or three (p, q, r); default: "
                          "the least-squares law's rule, 5 for the paper's law")
    for g in ("K0", "L1", "L2", "L3"):
        fly.add_argument(f"--{g}", type=_gain_list, help=f"{g} diagonal: one value or a comma list")
    fly.add_argument("--no-adapt", action="store_true", help="freeze the estimates at their initial values")
    fly.add_argument("--no-projection", action="store_true",
                     help="the paper's plain law: no projection of the control estimates (Remark 1)")
    fly.add_argument("--command-filter", action="store_true",
                     help="the constraint-aware law: command filters on omega_d and u with the aircraft's limits, "
                          "compensated errors for the adaptation (Farrell et al. 2009)")
    fly.add_argument("--adaptation", choices=("lyapunov", "ls"),
                     help="lyapunov: the paper's exact law (Eq. 21, 25; the default on the surrogate); ls (the "
                          "default on JSBSim): w2h and wuh from a least-squares identifier on filtered regressors, "
                          "gains from the control power and loop rate, the identifier's residual cancelled (the "
                          "modular design; gains ls_* in a --law file)")
    fly.add_argument("--design-noise", type=float, dest="design_noise_deg", metavar="DEG",
                     help="with --adaptation ls: the gains for sensors of this angle noise (deg, 1 sigma), "
                          "channel by channel from the actuators' rates and control power (law.modular_gains)")
    fly.add_argument("--sigma", type=float, help="sigma-modification: estimates leak to their initial values at this rate, 1/s")
    fly.add_argument("--singular-tol", type=float, dest="singular_tol",
                     help="stop when the Hadamard ratio |det M| / prod(row norms) of B or Dh falls below this "
                          "(default 0.1: it stops a bank towards 90 deg in (phi, theta, beta) at 84 deg; 1 is orthogonal rows, 0 singular)")
    fly.add_argument("--oracle", action="store_true", help="start every estimate at the truth: the surrogate's, or on jsbsim the "
                     "aircraft's identified set at the flight's condition (--params: that set; the "
                     "least-squares law then trusts it: no "
                     f"identification input, covariances from {KNOWN_MODEL_P0:g})")
    fly.add_argument("--sampled", action="store_true",
                     help="surrogate: run the law as a sampled controller at --rate (u held over each "
                          "step, the plant integrated by RK4 at 1 ms), as on JSBSim")
    fly.add_argument("--surface-limits", action="store_true",
                     help="surrogate: the aircraft's surface position and rate limits, as JSBSim's actuators "
                          "(the law sampled); compare gives them to its surrogate")
    fly.add_argument("--no-autothrottle", action="store_true", help="jsbsim: fly without the speed hold")
    _disturbance_options(fly)
    fly.add_argument("--record-hz", type=_positive, default=100.0,
                     help="timeseries.csv (and --acmi) sample rate (default 100)")
    fly.add_argument("--acmi", metavar="FILE", help="also write the run as a Tacview ACMI 2.2 flight recording")
    fly.add_argument("--flightgear", type=_host_port, metavar="[HOST:]PORT",
                     help="jsbsim: stream the flight to FlightGear through JSBSim's own output (its net FDM "
                          "packet over UDP, host default 127.0.0.1; fgfs --fdm=null --native-fdm=socket,in,60,,PORT,udp)")
    fly.add_argument("--realtime", action="store_true", help="jsbsim: pace the flight to the wall clock")
    fly.set_defaults(func=cmd_fly)

    ident = sub.add_parser("identify", help="identify the Eq. 28 parameters of an aircraft from JSBSim")
    ident.add_argument("--aircraft", default="f16", help="an aircraft's name (jsbadapt list; default f16)")
    ident.add_argument("--fc", default="FC1", help="the flight condition to trim at (default FC1)")
    ident.add_argument("--samples", type=int, default=3000, help="states sampled around the envelope (default 3000)")
    ident.add_argument("--seed", type=int, default=0, help="the sampling's random seed (default 0)")
    ident.add_argument("--out", help="parameter file to write (default runs/<aircraft>-<fc>.toml)")
    ident.set_defaults(func=cmd_identify)
    plot = sub.add_parser("plot", help="(re)draw the figure set of run directories")
    plot.add_argument("runs", nargs="+", help="run directories (summary.json, timeseries.csv)")
    plot.add_argument("--out", help="write figures here instead of into each run directory")
    plot.set_defaults(func=cmd_plot)

    report = sub.add_parser("report", help="several runs in one table, overlay figures and an HTML page")
    report.add_argument("runs", nargs="+", help="run directories of one output set")
    report.add_argument("--out", default="runs/report", help="output directory (default runs/report)")
    report.set_defaults(func=cmd_report)

    batch = sub.add_parser("batch", help="fly a campaign of cases in parallel, resumable; exit 1 if any fails")
    batch.add_argument("campaign", help="campaign file (TOML)")
    batch.add_argument("--out", required=True, help="output directory (started again: runs what is left)")
    batch.add_argument("--workers", type=int, help="processes on this machine (default: one a core)")
    batch.add_argument("--scheduler", help="address of a Dask distributed scheduler (pip install 'jsbadapt[dask]')")
    batch.add_argument("--no-progress", action="store_true", help="no progress bar")
    batch.set_defaults(func=cmd_batch)

    cmp_ = sub.add_parser("compare", help="fly the same law on JSBSim and on the surrogate; their differences")
    cmp_.add_argument("--aircraft", default="f16", help="an aircraft's name (jsbadapt list; default f16)")
    cmp_.add_argument("--fc", help="flight condition (default: the maneuver's)")
    cmp_.add_argument("--maneuver", default="f16-fig1", help="a maneuver's name (jsbadapt list) or a .toml file")
    cmp_.add_argument("--params", help="surrogate parameter file (default: the aircraft's set at --fc)")
    cmp_.add_argument("--rate", type=_positive, default=1000.0, help="the law's sample rate on both plants, Hz (default 1000)")
    cmp_.add_argument("--initial-wu-fraction", type=_positive,
                      help="both plants (default: as fly on JSBSim, 0.1, or 0.5 for the paper's law)")
    cmp_.add_argument("--adaptation", choices=("lyapunov", "ls"),
                      help="both plants under this law (default: the one fly flies on JSBSim, ls; lyapunov: the paper's)")
    cmp_.add_argument("--duration", type=_positive, help="override the maneuver's duration, s")
    cmp_.add_argument("--no-autothrottle", action="store_true", help="jsbsim: fly without the speed hold")
    cmp_.add_argument("--command-filter", action="store_true", help="both plants under the constraint-aware law")
    cmp_.add_argument("--surface-limits", action="store_true",
                      help="the surrogate with JSBSim's surface position and rate limits")
    _disturbance_options(cmp_)
    cmp_.add_argument("--open-loop", action="store_true",
                      help="replay JSBSim's recorded deflections through the surrogate instead")
    cmp_.add_argument("--no-plots", action="store_true", help="write no figures")
    cmp_.add_argument("--acmi", action="store_true",
                      help="also write each plant's run as a Tacview recording, flight.acmi in its folder")
    cmp_.add_argument("--out", help="output directory (default: under runs/, compare, the aircraft other than the "
                      "F-16, maneuver and condition, then for any comparison but the defaults' tags of what it "
                      "sets and a hash)")
    cmp_.set_defaults(func=cmd_compare)

    mk = sub.add_parser("make-aircraft", help="a JSBSim aircraft whose aerodynamics is an Eq. 28 parameter set")
    mk.add_argument("params", help="surrogate parameter file (TOML)")
    mk.add_argument("dir", help="aircraft directory to write (its name is the aircraft's)")
    mk.add_argument("--name", help="aircraft name (default: the directory's)")
    mk.add_argument("--weight-lbs", type=_positive, default=DEFAULT_WEIGHT_LBS,
                    help=f"the aircraft's weight, lbf (default {DEFAULT_WEIGHT_LBS:g}, the F-16's)")
    mk.add_argument("--ixx", type=_positive, default=DEFAULT_IXX_SLUG_FT2,
                    help=f"roll inertia, slug ft^2 (the others follow i1-i3; default {DEFAULT_IXX_SLUG_FT2:g}, the F-16's)")
    mk.set_defaults(func=cmd_make_aircraft)

    ob = sub.add_parser("onboard", help="an aircraft folder for a JSBSim model: surfaces, trims, identified sets, "
                                        "control signs and maneuvers sized to it")
    ob.add_argument("model", help="a stock JSBSim model's name (f15, T38, ...) or a model folder")
    ob.add_argument("--out", help="the aircraft folder to write (default aircraft/<model>)")
    ob.add_argument("--name", help="the aircraft's name (default: the folder's)")
    ob.add_argument("--fc", action="append", metavar="NAME=MACH@ALT_FT",
                    help="a flight condition, repeatable (default the paper's FC1=0.9@20000 and FC2=0.7@0)")
    ob.add_argument("--samples", type=int, default=3000, help="states sampled per identification (default 3000)")
    ob.add_argument("--rate-limits", metavar="R,Y,P", type=_gain_list,
                    help="the roll, yaw and pitch surfaces' rate limits (deg/s, or 1/s for a normalised one) "
                         "where the model's are not the aircraft's")
    ob.add_argument("--tune-command-filter", nargs="?", type=float, const=BUDGET_S, metavar="SECONDS",
                    help="after the maneuvers, search the constraint-aware law's gains for SECONDS (default "
                         f"{BUDGET_S:g}; 0: the F-16's table alone, the start) and write the best "
                         "[command_filtered_law] where it flies every maneuver")
    ob.set_defaults(func=cmd_onboard)

    lst = sub.add_parser("list", help="the aircraft and maneuvers found, and the folders searched for them")
    lst.set_defaults(func=cmd_list)

    mg = sub.add_parser("margins", help="gain and phase margins at each actuator of the law linearised about trim")
    mg.add_argument("--aircraft", default="f16", help="an aircraft's name (jsbadapt list; default f16)")
    mg.add_argument("--fc", default="FC1", help="the flight condition (default FC1)")
    mg.add_argument("--outputs", choices=("phi-alpha-beta", "phi-theta-beta"), default="phi-alpha-beta",
                    help="the output set the law flies (default phi-alpha-beta)")
    mg.add_argument("--rate", type=_positive, default=1000.0, help="the law's rate, Hz")
    mg.add_argument("--fdm-rate", type=_positive, help="JSBSim's rate, Hz (default as fly's)")
    mg.add_argument("--adaptation", choices=("lyapunov", "ls"), default="lyapunov",
                    help="whose gains: the paper's, or the least-squares law's (from the loop rate)")
    mg.set_defaults(func=cmd_margins)

    bench = sub.add_parser("bench", help="measure the law, JSBSim and the surrogate on this machine")
    bench.set_defaults(func=cmd_bench)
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
    except InputError as exc:       # the prefix argparse gives the command's own usage errors
        print(f"jsbadapt {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"jsbadapt {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:     # the reader went away (jsbadapt list | head): stop quietly, as SIGPIPE would
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except Exception as exc:   # a bug, not bad input: one line, the traceback on request
        if os.environ.get("JSBADAPT_DEBUG"):
            raise
        print(f"jsbadapt {args.command}: internal error: {type(exc).__name__}: {exc} (set JSBADAPT_DEBUG=1 for "
              "the traceback)", file=sys.stderr)
        return 3


if __name__ == "__main__":
    sys.exit(main())
