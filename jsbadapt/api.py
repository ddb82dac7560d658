"""The Python door: ``jsbadapt.fly``, ``compare``, ``batch``, ``identify`` and ``onboard``.

Keyword arguments mirror the command's options (``--initial-wu-fraction`` is
``initial_wu_fraction``; a ``--no-X`` switch is ``X=False``) and are checked as the command checks
them (:mod:`jsbadapt.options`; bad input raises :class:`jsbadapt.errors.InputError`). Each returns
a result object that says how the run ended and can write itself (``write(dir)``) and draw its
figures (``plot()``). The command line (:mod:`jsbadapt.cli`) is a thin layer over these functions.
"""

from __future__ import annotations

import csv
import math
import shutil
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import files, options
from .errors import InputError

__all__ = ["fly", "case", "compare", "batch", "identify", "onboard", "FlightResult", "Comparison", "Campaign",
           "Identification", "Onboarding"]

def _units(name: str) -> str:
    if name == "t":
        return "s"
    for suffix, unit in (("_deg_s", "deg/s"), ("_deg", "deg"), ("_fps", "ft/s"), ("_ft", "ft"), ("_g", "g"), ("_norm", "normalised"),
                         ("_hat", "the parameter's")):
        if name.endswith(suffix):
            return unit
    return "1"


@dataclass
class FlightResult:
    """One flown case: its record by name (``flight["alpha_deg"]``, every loop step), its summary
    (the ``summary.json``), how it ended, and where it was written (``dir``, or None)."""

    case: object
    prepared: object = field(repr=False)
    result: object = field(repr=False)
    summary: dict = field(repr=False)
    dir: Path | None = None

    @property
    def diverged(self) -> bool:
        return self.result.diverged

    @property
    def reason(self) -> str:
        return self.result.reason

    @property
    def diverged_at_s(self) -> float | None:
        return self.result.diverged_at_s

    @property
    def columns(self) -> dict:
        """Every recorded column by name (units in the names: deg, deg_s, fps, ft, g), (n,) each."""
        return self.result.columns()

    @property
    def units(self) -> dict:
        """Each column's unit."""
        return {name: _units(name) for name in self.columns}

    def __getitem__(self, name: str) -> np.ndarray:
        columns = self.columns
        if name not in columns:
            raise KeyError(f"no column {name!r} (known: {', '.join(columns)})")
        return columns[name]

    def table(self) -> str:
        """The run's figures beside the paper's, as ``jsbadapt fly`` prints them."""
        from . import metrics
        return metrics.table(self.summary, self.summary["reference"])

    def write(self, directory, record_hz: float = 100.0, plots: bool = True) -> Path:
        """Write the run folder (``summary.json``, ``timeseries.csv`` at ``record_hz``, and the figure
        set unless ``plots=False``) whole into ``directory``."""
        from .plots import FIGURE_NAMES, figure_set
        from .record import RUN_FILES, write_run
        record_hz = options.positive(record_hz)
        out = files.check_output_dir(directory)
        with files.written_whole(out, RUN_FILES + FIGURE_NAMES) as tmp:
            write_run(tmp, self.result, self.summary, record_hz)
            if plots:
                figure_set(tmp)
        self.dir = out
        return out

    def write_acmi(self, path, record_hz: float = 100.0) -> Path:
        """The run as a Tacview ACMI file (:mod:`jsbadapt.acmi`), a frame at ``record_hz``."""
        from . import acmi
        record_hz, p = options.positive(record_hz), self.prepared
        return acmi.write_run(acmi.check_path(path), self.result, self.summary, p.aircraft, p.fc, record_hz)

    def plot(self, directory=None) -> list[Path]:
        """Draw the figure set (PNG files) into ``directory``, by default the folder the run was
        written to; the files' paths."""
        from .plots import figure_set
        if self.dir is None:
            raise InputError("the flight is not written yet: write(dir) first, or plot(dir) into a folder")
        return figure_set(self.dir, directory)


def _fly_case(plant, aircraft, fc, maneuver, params, rate, initial_wu_fraction, duration, law, gains: dict,
              adapt, projection, command_filter, adaptation, oracle, sampled, surface_limits, autothrottle,
              disturbances: dict, flightgear, realtime):
    from .case import Case, law_for, load_law_file
    if plant == "jsbsim" and (sampled or surface_limits):
        raise InputError("--sampled and --surface-limits are the surrogate's: JSBSim is flown sampled, "
                         "through its own actuators")
    if plant == "surrogate" and not autothrottle:
        raise InputError("--no-autothrottle is JSBSim's: the surrogate holds its speed")
    rate = options.positive(rate)
    law_data = load_law_file(law) if law else {}
    values = {k: v for k, v in law_data.items() if k not in ("initial_wu_fraction", "initial_estimates")}
    values.update({k: v for k, v in gains.items() if v is not None})
    if adaptation is not None:
        values["adaptation"] = adaptation
    fraction = initial_wu_fraction if initial_wu_fraction is not None else law_data.get("initial_wu_fraction")
    try:
        cfg = law_for(aircraft, command_filter, values, adapt=adapt, rate_hz=rate, plant=plant,
                      initial_estimates=law_data.get("initial_estimates"), oracle=oracle)
    except InputError as e:
        if not law:
            raise
        given = [k for k, v in gains.items() if v is not None] + (["adaptation"] if adaptation is not None else [])
        if given:       # the file's values, the command line's, or the two together
            raise InputError(f"{e} (the law file {law} with the command line's {', '.join(given)})") from None
        raise InputError(f"{law}: {e}") from None
    return Case(plant=plant, aircraft=aircraft, fc=fc, maneuver=maneuver, params=params, rate_hz=rate,
                duration_s=None if duration is None else options.positive(duration),
                initial_wu_fraction=None if fraction is None else options.positive(fraction),
                initial_estimates=dict(law_data.get("initial_estimates", {})),
                law=cfg, autothrottle=autothrottle, oracle=oracle, sampled=sampled, projection=projection,
                command_filter=command_filter, surface_limits=surface_limits,
                flightgear=None if flightgear is None else options.host_port(flightgear), realtime=realtime,
                **disturbances)


def _disturbances(turbulence, turbulence_seed, wind, gust, gust_direction, gust_start, gust_durations, fdm_rate,
                  sensor_noise, sensor_delay, sensor_seed) -> dict:
    """The Case fields of the disturbance options (``fly`` and ``compare`` share them). An option that
    shapes a disturbance not flown (a seed, the gust's direction or timing) is refused, not dropped."""
    from .case import Case
    gust = options.finite(gust)
    shaped = ((turbulence_seed, "turbulence_seed (--turbulence-seed)", turbulence, "turbulence (--turbulence)"),
              (sensor_seed, "sensor_seed (--sensor-seed)", sensor_noise, "sensor_noise (--sensor-noise)"),
              *((value, name, gust or None, "a gust (--gust)") for value, name in (
                  (gust_direction, "gust_direction (--gust-direction)"), (gust_start, "gust_start (--gust-start)"),
                  (gust_durations, "gust_durations (--gust-durations)"))))
    for given, name, needs, needed in shaped:
        if given is not None and needs is None:
            raise InputError(f"{name} shapes a disturbance this flight does not have: give {needed} too")
    return {"turbulence": turbulence,
            "turbulence_seed": Case.turbulence_seed if turbulence_seed is None else options.whole(turbulence_seed),
            "wind_ned_fps": tuple(options.ned(wind)), "gust_fps": gust,
            "gust_direction_ned": Case.gust_direction_ned if gust_direction is None
            else tuple(options.ned(gust_direction)),
            "gust_start_s": Case.gust_start_s if gust_start is None else options.finite(gust_start),
            "gust_durations_s": Case.gust_durations_s if gust_durations is None
            else tuple(options.numbers(gust_durations)),
            "fdm_rate_hz": None if fdm_rate is None else options.positive(fdm_rate),
            "sensor_noise_deg": None if sensor_noise is None else tuple(options.noise(sensor_noise)),
            "sensor_delay_s": options.finite(sensor_delay),
            "sensor_seed": Case.sensor_seed if sensor_seed is None else options.whole(sensor_seed)}


def case(*, plant: str = "jsbsim", aircraft: str = "f16", fc: str | None = None, maneuver: str = "f16-fig1",
        params: str | None = None, rate: float = 1000.0, initial_wu_fraction: float | None = None,
        duration: float | None = None, law: str | None = None, c11=None, c22=None, K0=None, L1=None, L2=None,
        L3=None, adapt: bool = True, projection: bool = True, command_filter: bool = False,
        adaptation: str | None = None, design_noise_deg: float | None = None, sigma: float | None = None,
        singular_tol: float | None = None, oracle: bool = False, sampled: bool = False,
        surface_limits: bool = False, autothrottle: bool = True, turbulence: str | None = None,
        turbulence_seed: int | None = None, wind=(0.0, 0.0, 0.0), gust: float = 0.0, gust_direction=None,
        gust_start: float | None = None, gust_durations=None, fdm_rate: float | None = None,
        sensor_noise=None, sensor_delay: float = 0.0, sensor_seed: int | None = None, flightgear=None,
        realtime: bool = False) -> object:
    """The :class:`jsbadapt.case.Case` that ``jsbadapt fly``'s options describe (see ``jsbadapt fly
    --help`` for each; gains given here stand over those of the ``law`` file), checked as the command
    checks them. :func:`fly` flies it; the Gymnasium environments (:mod:`jsbadapt.envs`) take it too."""
    gains = {"c11": None if c11 is None else options.gain_list(c11),
             "c22": None if c22 is None else options.gain_list(c22),
             **{k: None if v is None else options.gain_list(v) for k, v in (("K0", K0), ("L1", L1), ("L2", L2),
                                                                           ("L3", L3))},
             "sigma": sigma, "singular_tol": singular_tol, "design_noise_deg": design_noise_deg}
    return _fly_case(plant, aircraft, fc, maneuver, params, rate, initial_wu_fraction, duration, law, gains, adapt,
                     projection, command_filter, adaptation, oracle, sampled, surface_limits, autothrottle,
                     _disturbances(turbulence, turbulence_seed, wind, gust, gust_direction, gust_start,
                                   gust_durations, fdm_rate, sensor_noise, sensor_delay, sensor_seed),
                     flightgear, realtime)


def fly(*, out=None, record_hz: float = 100.0, plots: bool = True, acmi=None, **case_options) -> FlightResult:
    """Fly a maneuver under the adaptive law, as ``jsbadapt fly`` does: ``case_options`` are
    :func:`case`'s (``plant``, ``maneuver``, ``rate``, ``initial_wu_fraction``, ...). ``out``: a
    folder to write the run into (``True``: the command's default, ``runs/`` and
    :func:`jsbadapt.case.run_name`, ``runs/f16-fig1-jsbsim-FC1`` for the main job;
    None: write nothing, see :meth:`FlightResult.write`) with ``record_hz`` and ``plots``; ``acmi`` a
    Tacview file to write (:meth:`FlightResult.write_acmi`); both checked before the flight."""
    from . import acmi as acmi_mod
    from .case import prepare, run_name
    from .runner import fly as fly_case
    c = case(**case_options)
    p = prepare(c)       # every problem of the input, and of the output folder, before the flight
    if out is True:
        out = Path("runs") / run_name(c, p)
    record_hz = options.positive(record_hz)
    if out is not None:
        files.check_output_dir(out)
    if acmi:
        acmi_mod.check_path(acmi)
    result, summary = fly_case(c, p)
    flight = FlightResult(c, p, result, summary)
    if out is not None:
        flight.write(out, record_hz, plots)
    if acmi:
        flight.write_acmi(acmi, record_hz)
    return flight


def _copy_folder(source: Path, directory) -> Path:
    """A copy of the folder ``source`` written whole into ``directory`` (checked first)."""
    out = files.check_output_dir(directory)
    with files.written_whole(out) as tmp:
        shutil.copytree(source, tmp, dirs_exist_ok=True)
    return out


@dataclass
class Comparison:
    """The same law flown on JSBSim and on the surrogate (or JSBSim's deflections replayed through
    the surrogate): ``report`` is ``compare.json``; both runs and the figures are in ``dir``."""

    report: dict
    dir: Path

    @property
    def diverged(self) -> list[str]:
        """One phrase for each plant that diverged (empty: neither did)."""
        from .comparison import divergences
        return divergences(self.report)

    def headline(self) -> str:
        from .comparison import headline
        return headline(self.report)

    def write(self, directory) -> Path:
        """A copy of the comparison's folder in ``directory``."""
        return _copy_folder(self.dir, directory)

    def plot(self) -> list[Path]:
        """The comparison's figures (written with it unless ``plots=False``)."""
        return sorted(self.dir.glob("*.png"))


def compare(*, aircraft: str = "f16", fc: str | None = None, maneuver: str = "f16-fig1", params: str | None = None,
            rate: float = 1000.0, initial_wu_fraction: float | None = None, duration: float | None = None,
            autothrottle: bool = True, command_filter: bool = False, surface_limits: bool = False,
            adaptation: str | None = None, turbulence: str | None = None,
            turbulence_seed: int | None = None, wind=(0.0, 0.0, 0.0), gust: float = 0.0, gust_direction=None,
            gust_start: float | None = None, gust_durations=None, fdm_rate: float | None = None,
            sensor_noise=None, sensor_delay: float = 0.0, sensor_seed: int | None = None, open_loop: bool = False,
            plots: bool = True, acmi: bool = False, out=True) -> Comparison:
    """Fly the same law on JSBSim and the surrogate, as ``jsbadapt compare`` does, into the folder
    ``out`` (``True``: ``runs/`` and :func:`jsbadapt.case.run_name`,
    ``runs/compare-f16-fig1-FC1`` by default); ``acmi``: each plant's run
    folder also gets its Tacview recording, ``flight.acmi``."""
    from .comparison import OUTPUTS, compare as compare_case
    from .case import Case, law_for, prepare, run_name
    rate = options.positive(rate)
    # both plants under the law fly flies on JSBSim (unless told another)
    law = law_for(aircraft, command_filter, {"adaptation": adaptation}, rate_hz=rate, plant="jsbsim")
    case = Case(aircraft=aircraft, fc=fc, maneuver=maneuver, params=params, rate_hz=rate, law=law,
                initial_wu_fraction=None if initial_wu_fraction is None else options.positive(initial_wu_fraction),
                duration_s=None if duration is None else options.positive(duration), autothrottle=autothrottle,
                command_filter=command_filter, surface_limits=surface_limits,
                **_disturbances(turbulence, turbulence_seed, wind, gust, gust_direction, gust_start, gust_durations,
                                fdm_rate, sensor_noise, sensor_delay, sensor_seed))
    p = prepare(case)          # the input's problems before either flight
    if out is True:
        out = Path("runs") / run_name(case, p, prefix=("compare",), extra=("open-loop",) if open_loop else (),
                                      plant=False)
    out = files.check_output_dir(out)
    with files.written_whole(out, OUTPUTS) as tmp:
        report = compare_case(case, tmp, open_loop=open_loop, plots=plots, acmi=acmi)
    return Comparison(report, out)


@dataclass
class Campaign:
    """A campaign flown (or resumed) into ``dir``: its ``summary`` (``summary.json``) and its
    results table (``results``: one list a column of :mod:`jsbadapt.results_table`, None for null)."""

    summary: dict
    dir: Path

    @property
    def passed(self) -> bool:
        s = self.summary
        return s["failed"] == 0 and s["done"] == s["cases"]

    @property
    def results(self) -> dict:
        from .results_table import COLUMNS, FLOAT, INT, BOOL
        with open(self.dir / "results.csv", newline="") as f:
            rows = list(csv.DictReader(f))
        kinds = {FLOAT: float, INT: int, BOOL: lambda v: v == "True"}
        return {name: [None if r[name] == "" else kinds.get(kind, str)(r[name]) for r in rows]
                for name, kind, _ in COLUMNS}

    def report(self) -> str:
        from .campaign import report
        return report(self.summary)

    def write(self, directory) -> Path:
        """A copy of the campaign's folder in ``directory``."""
        return _copy_folder(self.dir, directory)

    def plot(self, directory=None) -> list[Path]:
        """``campaign_e_max.png`` (a histogram of each output's largest error over the cases flown to
        the end) into ``directory``, by default the campaign's folder."""
        from .plots import campaign
        out = Path(directory or self.dir)
        out.mkdir(parents=True, exist_ok=True)
        return [campaign(self.results, out / "campaign_e_max.png", f"Campaign {self.summary['campaign']}: "
                         f"{self.summary['passed']}/{self.summary['cases']} passed")]


def batch(campaign, out, *, workers: int | None = None, scheduler: str | None = None,
          progress: bool = False) -> Campaign:
    """Fly a campaign file's cases in parallel into ``out``, resumable, as ``jsbadapt batch`` does."""
    from .campaign import run_campaign
    if workers is not None:
        options.at_least(workers, 1, "--workers")
    out = files.check_output_dir(out)
    return Campaign(run_campaign(campaign, out, workers, scheduler, progress=progress), out)


@dataclass
class Identification:
    """The Eq. 28 parameters of an aircraft at a flight condition, identified from JSBSim:
    ``params`` (a :class:`jsbadapt.params.ParameterSet`, its fit quality in ``params.identification``)."""

    params: object
    aircraft: str        # as given: a name on the search path, or a folder
    name: str
    fc: str
    samples: int
    seed: int
    path: Path | None = None       # where write() wrote it

    def table(self) -> str:
        """The fit per equation and each parameter's value and excitation, as ``jsbadapt identify`` prints."""
        from .identification import POORLY_EXCITED
        from .params import PLANT_ONLY_NAMES, W1_NAMES, W2_NAMES, WU_NAMES
        ps, q = self.params, self.params.identification
        lines = [f"{self.name} {self.fc}: trimmed at V {ps.fc.V_fps:.1f} ft/s, alpha0 {ps.fc.alpha0_deg:.3f} deg, "
                 f"{self.samples} sampled states", f"{'equation':<10} {'R^2':>8} {'rel RMS residual':>17}"]
        lines += [f"{eq:<10} {v['R2']:8.4f} {v['rel_rms_residual']:17.4f}" for eq, v in q["equations"].items()]
        lines.append(f"{'parameter':<16} {'value':>11} {'rel std err':>12}")
        for name in W1_NAMES + W2_NAMES + WU_NAMES + PLANT_ONLY_NAMES:
            flag = "  poorly excited" if name in q["poorly_excited"] else ""
            lines.append(f"{name:<16} {ps.value(name):11.5g} {q['rel_std_error'][name]:12.3g}{flag}")
        if q["poorly_excited"]:
            lines.append(f"poorly excited (relative standard error over {POORLY_EXCITED:g}): "
                         f"{', '.join(q['poorly_excited'])}")
        return "\n".join(lines)

    def write(self, path) -> Path:
        """The parameter file (TOML), with the command that makes it again in its header."""
        from . import params as params_mod
        path = _parameter_path(path)
        header = (f"Eq. 28 parameters of {self.name} at {self.fc}, identified from JSBSim by\n"
                  f"  jsbadapt identify --aircraft {self.aircraft} --fc {self.fc} --samples {self.samples} "
                  f"--seed {self.seed} --out {path}\n"
                  f"[trim] holds the deflections at trim: the model's u is measured from them.")
        params_mod.save(self.params, path, header)
        self.path = path
        return path

    def plot(self, directory) -> list[Path]:
        """``identification.png`` (each parameter's relative standard error) into ``directory``."""
        from .identification import POORLY_EXCITED
        from .plots import identification
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        return [identification(self.params, out / "identification.png",
                               f"{self.name} {self.fc}: {self.samples} sampled states", POORLY_EXCITED)]


def _parameter_path(path) -> Path:
    path = Path(path)
    if path.is_dir():
        raise InputError(f"--out {path} is a folder: name the parameter file to write")
    files.check_output_dir(path.parent)
    return path


def identify(*, aircraft: str = "f16", fc: str = "FC1", samples: int = 3000, seed: int = 0,
             out=None) -> Identification:
    """Identify the Eq. 28 parameters of an aircraft from JSBSim, as ``jsbadapt identify`` does;
    ``out`` a parameter file to write (``True``: ``runs/<aircraft>-<fc>.toml``), checked first."""
    from .aircraft import load_aircraft
    from .identification import JSBSimEvaluator, identify as identify_set
    options.at_least(samples, 100, "--samples")
    options.at_least(seed, 0, "--seed")
    ac = load_aircraft(aircraft)
    if out is True:
        out = Path("runs") / f"{ac.name}-{fc}.toml"
    if out is not None:
        out = _parameter_path(out)       # before the identification, not after it
    result = Identification(identify_set(JSBSimEvaluator(ac, fc), samples, seed), aircraft, ac.name, fc, samples, seed)
    if out is not None:
        result.write(out)
    return result


@dataclass
class Onboarding:
    """An aircraft folder written for a JSBSim model (``dir``, the aircraft ``name``): the Eq. 28 sets
    identified at each flight condition it trims at (``sets``, :class:`jsbadapt.params.ParameterSet`
    by name), its ``[control_signs]`` (None where the sets do not agree on them) and each maneuver
    it sized (``maneuvers``: a :class:`jsbadapt.onboarding.SizedManeuver` by ``(kind, fc)``) and, where
    asked, the constraint-aware law's gain search (``command_filter``, :class:`jsbadapt.tuning.Search`)."""

    dir: Path
    name: str
    sets: dict
    signs: dict | None
    maneuvers: dict
    command_filter: object = None

    @property
    def aircraft(self):
        """The aircraft (:class:`jsbadapt.aircraft.Aircraft`) as ``fly(aircraft=...)`` loads it."""
        from .aircraft import load_aircraft
        return load_aircraft(str(self.dir))

    def table(self) -> str:
        """Each sized maneuver: its poles' and pitch target's scales and how its sizing flight ended."""
        lines = [f"{self.name}: " + ", ".join(f"{fc} (M {ps.fc.mach:g}, {ps.fc.altitude_ft:g} ft)"
                                             for fc, ps in self.sets.items())]
        for (kind, fc), sized in self.maneuvers.items():
            flown = sized.flight
            end = (f"diverged at {flown['diverged_at_s']:.1f} s" if flown["diverged"] else
                   "e_max " + ", ".join(f"{v:.3g}" for v in flown["e_max_deg"]) + " deg")
            lines.append(f"  {kind}-{fc}: {sized.text()}: {end}")
        return "\n".join(lines)

    def write(self, directory) -> Path:
        """A copy of the aircraft folder in ``directory``."""
        return _copy_folder(self.dir, directory)

    def plot(self, directory=None) -> list[Path]:
        """``identification-<fc>.png`` (each parameter's relative standard error) for each set, into
        ``directory``, by default the aircraft's folder."""
        from .identification import POORLY_EXCITED
        from .plots import identification
        out = Path(directory or self.dir)
        out.mkdir(parents=True, exist_ok=True)
        return [identification(ps, out / f"identification-{fc}.png", f"{self.name} {fc}: identified set",
                               POORLY_EXCITED) for fc, ps in self.sets.items()]


def onboard(model: str, *, out=None, name: str | None = None, fc=None, samples: int = 3000, rate_limits=None,
            tune_command_filter: float | None = None, progress: bool = False) -> Onboarding:
    """Write an aircraft folder for a JSBSim ``model`` (a stock model's name or a model folder), as
    ``jsbadapt onboard`` does: ``out`` the folder (default ``aircraft/<name>``), ``name`` the
    aircraft's (default the folder's), ``fc`` flight conditions as ``"NAME=MACH@ALT_FT"`` strings
    (default the paper's FC1 and FC2), ``samples`` states per identification, ``rate_limits`` the
    roll, yaw and pitch surfaces' rate limits (3,: deg/s, or 1/s for a normalised surface) where the
    model's are not the aircraft's; ``tune_command_filter`` seconds of search for the constraint-aware
    law's gains after the maneuvers (``[command_filtered_law]``; None: no search, 0: the start
    alone); ``progress`` prints what it finds and flies, as the command does."""
    from .onboarding import model_file, onboard as onboard_model, parse_condition
    conditions = [parse_condition(t) for t in fc] if fc else None
    if conditions and len({c[0] for c in conditions}) != len(conditions):
        raise InputError("--fc: each condition needs its own name")
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 100:
        raise InputError(f"--samples must be at least 100, got {samples}")
    rates = None if rate_limits is None else options.gain_list(rate_limits)
    if rates is not None and (not isinstance(rates, list) or len(rates) != 3):
        raise InputError(f"--rate-limits: three rates (the roll, yaw and pitch surfaces'), got {rates!r}")
    budget = tune_command_filter
    if budget is not None and (isinstance(budget, bool) or not isinstance(budget, (int, float))
                               or not (math.isfinite(budget) and budget >= 0)):
        raise InputError(f"--tune-command-filter: a non-negative number of seconds, got {budget!r}")
    name = name or (Path(out).name if out else model_file(model)[1])
    out = files.check_output_dir(Path(out) if out else Path("aircraft") / name)
    command = "jsbadapt onboard " + " ".join([model] + [f"--fc {t}" for t in fc or []]
                                             + ([f"--rate-limits {','.join(f'{v:g}' for v in rates)}"] if rates else [])
                                             + ([f"--samples {samples}"] if samples != 3000 else [])
                                             + ([f"--tune-command-filter {budget:g}"] if budget is not None else []))
    with files.written_whole(out) as tmp:
        report = onboard_model(model, tmp, conditions, samples, 0, rates, name, command,
                               say=print if progress else (lambda *_: None), shown=out, tune_budget_s=budget)
    return Onboarding(out, name, report["sets"], report["signs"], report["maneuvers"], report.get("command_filter"))
