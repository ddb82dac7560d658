"""Mutation testing of the core with Cosmic Ray: plant small bugs one at a time, run the tests that
should catch them, and list the ones that survive.

    pip install -e ".[mutation]"
    python scripts/mutation.py [--modules command outputs model] [--sample 200] [--seed 2026]

It works on a clone of HEAD in a temporary folder (Cosmic Ray edits the sources in place). The
modules numba compiles into the kernels (:func:`jsbadapt.kernel_cache.kernel_modules`) are tested
with its JIT off (``NUMBA_DISABLE_JIT=1``: a mutant then costs no compilation; the kernels run as
the Python they are written in); the others (the plants, the campaigns) with it on, the kernels
compiled once by the baseline run and loaded from numba's cache by every mutant (an edit to a
module outside the kernels keeps the cache). Of a module only partly in the core, the mutants
outside its :data:`SCOPE` are left out; ``law-ls`` mutates law.py's least-squares code alone (its
:data:`SCOPE`, with its own tests), ``law-s25`` and ``law-s26`` sessions 25's and 26's parts of it, ``law`` the whole module. Operators that cannot make a plausible bug here are left out:
bitwise, shift, power, modulo and floor-division replacements, removing a decorator (``@njit``
only), ``True``/``False`` swaps (``cache=True`` only). ``--sample N`` draws N of the remaining
mutants at random. It prints the share killed and the diff of every survivor, and keeps the
session in ``runs/mutation/<modules>.sqlite`` (``cr-report`` reads it).
"""

from __future__ import annotations

import argparse
import ast
import random
import sqlite3
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
# the tests that should catch a bug in each module, run with the JIT off
TESTS = {
    "command": ["tests/test_command_generator.py", "tests/test_defaults.py", "tests/test_fast_law.py",
                "tests/test_lyapunov.py"],
    "outputs": ["tests/test_model_layout.py", "tests/test_jacobians.py", "tests/test_fast_law.py",
                "tests/test_lyapunov.py"],
    "model": ["tests/test_model_layout.py", "tests/test_jacobians.py", "tests/test_fast_law.py",
              "tests/test_lyapunov.py"],
    "law": ["tests/test_law_helpers.py", "tests/test_defaults.py", "tests/test_fast_law.py", "tests/test_lyapunov.py",
            "tests/test_jacobians.py", "tests/test_constraint_aware.py::test_allocation_is_the_bounded_weighted_least_squares",
            "tests/test_constraint_aware.py::test_a_saturated_aileron_is_not_answered_with_rudder",
            "tests/test_modular.py::test_the_identifiers_lyapunov_function_never_rises_on_the_design_model",
            "tests/test_modular.py::test_the_predictor_is_one_euler_step_of_the_design_model_at_the_estimates",
            "tests/test_robustness.py::test_sign_pattern_that_admits_a_singular_Dh_is_refused",
            "tests/test_robustness.py::test_the_other_sign_pattern_that_admits_a_singular_Dh_is_refused",
            "tests/test_robustness.py::test_every_control_estimate_is_held_within_its_ceiling_on_both_sides",
            "tests/test_robustness.py::test_each_surfaces_own_effectiveness_is_held_its_margin_from_zero",
            "tests/test_robustness.py::test_a_cross_derivative_of_the_wrong_sign_is_outside",
            "tests/test_default_law.py::test_the_rule_holds_each_channels_gearing_and_the_sample_rate_cap",
            "tests/test_default_law.py::test_the_knee_gives_the_paper_gain_below_and_the_large_one_beyond",
            "tests/test_ls_regressor.py", "tests/test_z_alpha_identifier.py", "tests/test_ls_law_mutants.py",
            "tests/test_hedge.py::test_the_hedged_laws_lyapunov_function_falls_by_its_dissipation_while_the_surfaces_are_held"],
    # law.py's least-squares code alone (its SCOPE): the pure-function tests, then short flights
    # (the plain-Python test is left out: it compiles the law, 27 s, and catches only a mutant numba
    # cannot type; so is the hedge's JSBSim flight, 2 x 10 s, minutes with the JIT off)
    "law-ls": ["tests/test_law_helpers.py", "tests/test_ls_regressor.py", "tests/test_z_alpha_identifier.py",
               "tests/test_ls_law_mutants.py",
               "--deselect=tests/test_law_helpers.py::test_the_law_runs_as_plain_python_with_the_jit_off",
               "tests/test_default_law.py::test_the_rule_holds_each_channels_gearing_and_the_sample_rate_cap",
               "tests/test_default_law.py::test_the_default_law_carries_the_identification_input_where_the_rate_allows",
               "tests/test_modular.py::test_the_identification_input_is_added_to_the_command",
               "tests/test_default_law.py::test_z_alpha_is_learnt_in_the_first_seconds_of_f16_fig1",
               "tests/test_default_law.py::test_the_controller_with_the_residual_cancelled_is_input_to_state_stable",
               "tests/test_default_law.py::test_calm_air_at_100_hz_from_ten_percent_tracks_within_three_times_the_papers_errors",
               "tests/test_hedge.py::test_the_hedged_laws_lyapunov_function_falls_by_its_dissipation_while_the_surfaces_are_held"],
    # session 25's least-squares code (its SCOPE): Dh's floor and guard, the covariances' start, the
    # identifier with its latency register; the pure-function tests, then the identifier's Lyapunov
    # function on the design model
    "law-s25": ["tests/test_law_helpers.py", "tests/test_ls_regressor.py", "tests/test_ls_law_mutants.py",
                "--deselect=tests/test_law_helpers.py::test_the_law_runs_as_plain_python_with_the_jit_off",
                "tests/test_robustness.py::test_dh_ratio_floor_is_the_sets_least_ratio_and_a_corner_reaches_it",
                "tests/test_robustness.py::test_dh_ratio_floor_is_the_roll_rows_corner_where_the_rudders_roll_turns_it_most",
                "tests/test_modular.py::test_the_identifiers_lyapunov_function_never_rises_on_the_design_model"],
    # session 26's code (its SCOPE): the hedge's per-surface rate limit, the roll damping's bound (the
    # rate's projection and the estimates' clamp) and their options' checks; the pure-function tests
    "law-s26": ["tests/test_law_helpers.py", "tests/test_ls_law_mutants.py",
                "--deselect=tests/test_law_helpers.py::test_the_law_runs_as_plain_python_with_the_jit_off",
                "tests/test_hedge.py::test_the_rate_hedge_is_named_for_all_surfaces_or_each"],
    # the plants' surface plumbing: commands in, actuators, positions out, trim; short JSBSim flights
    "jsbsim_plant": ["tests/test_jsbsim_plant.py::test_each_surface_reads_the_commanded_deflection",
                     "tests/test_fdm_rate_gust.py::test_a_100_hz_command_holds_over_ten_1_khz_fdm_steps",
                     "tests/test_fdm_rate_gust.py::test_the_cosine_gust_reaches_the_aircraft",
                     "tests/test_constraint_aware.py::test_a_command_acts_from_the_next_step_on_jsbsim_and_on_the_limited_surrogate",
                     "tests/test_constraint_aware.py::test_surrogate_surface_limits_are_jsbsims",
                     "tests/test_onboard.py::test_t38_pass_through_drives_both_ailerons_and_every_engine",
                     "tests/test_onboard.py::test_f15_pass_through_elevator_moves_at_its_rate_to_its_limit",
                     "tests/test_plant_plumbing.py"],
    "surrogate": ["tests/test_constraint_aware.py::test_a_command_acts_from_the_next_step_on_jsbsim_and_on_the_limited_surrogate",
                  "tests/test_constraint_aware.py::test_surrogate_surface_limits_are_jsbsims",
                  "tests/test_constraint_aware.py::test_the_integrator_does_not_wind_up_while_the_aileron_saturates",
                  "tests/test_surrogate_flights.py", "tests/test_plant_plumbing.py"],
    "passthrough": ["tests/test_jsbsim_plant.py::test_no_fly_by_wire_path_is_left",
                    "tests/test_jsbsim_plant.py::test_each_surface_reads_the_commanded_deflection",
                    "tests/test_jsbsim_plant.py::test_untrimmable_flight_condition_is_bad_input",
                    "tests/test_onboard.py::test_t38_pass_through_drives_both_ailerons_and_every_engine",
                    "tests/test_onboard.py::test_f15_pass_through_elevator_moves_at_its_rate_to_its_limit",
                    "tests/test_onboard.py::test_a_derived_property_with_a_gain",
                    "tests/test_onboard.py::test_f4n_whose_fcs_lives_in_system_files_flies_through_the_pass_through",
                    "tests/test_constraint_aware.py::test_surrogate_surface_limits_are_jsbsims",
                    "tests/test_plant_plumbing.py"],
    # campaign resume: what is done, what a resume flies, the summary judged again (surrogate campaigns)
    "campaign": ["tests/test_campaign_resume.py", "tests/test_batch.py::test_resumed_campaign_is_judged_by_its_bounds_now"],
}
# flights of the law, seconds each with the JIT off: run after the quick tests
SLOW = {"tests/test_lyapunov.py",
        "tests/test_default_law.py::test_the_controller_with_the_residual_cancelled_is_input_to_state_stable",
        "tests/test_default_law.py::test_calm_air_at_100_hz_from_ten_percent_tracks_within_three_times_the_papers_errors",
        "tests/test_hedge.py::test_the_hedged_laws_lyapunov_function_falls_by_its_dissipation_while_the_surfaces_are_held"}
# of a module only partly in the core, the definitions that are (top-level, or Class.method): the
# JSBSim plant's step, command, surface positions, state and trim constants (not its gust,
# turbulence or FlightGear stream), the pass-through's actuator channels and trim, the
# campaign's resume and summary (not its loading, drawing or schedulers), and law-ls: law.py's
# least-squares code (not the Lyapunov law's, the command filter's or the allocation)
SCOPE = {
    "jsbsim_plant": {"JSBSimPlant.__init__", "JSBSimPlant.reset", "JSBSimPlant.reading", "JSBSimPlant.state",
                     "JSBSimPlant.known", "JSBSimPlant.apply", "JSBSimPlant.advance", "JSBSimPlant._run_steps",
                     "JSBSimPlant.surface_positions", "JSBSimPlant._step_closure", "JSBSimPlant.stepper"},
    "passthrough": {"_passthrough_channel", "trim_level"},
    "campaign": {"judge", "_finish_case", "done_ids", "run_campaign", "summarise", "_group_key", "_group"},
    # the least-squares (modular) law's newer code: its gain and identification rules, the
    # identification input, the residual estimators, z_alpha's identifier, the projection, the hedge
    "law-ls": {"_held_share", "identification_input", "modular_gains", "_excited", "_output_residual",
               "_output_residual_into", "_residual", "_residual_axis", "_ls_w1_into", "_project_ls_rate",
               "initial_state", "_hedge_into", "_beyond_reach", "_reached"},
    "law-s25": {"dh_ratio_floor", "initial_state", "_ls_into", "_late", "LawConfig.guard"},
    "law-s26": {"_beyond_reach", "_project_ls_rate", "project_estimates", "LawConfig.__post_init__"},
}
# a part of a module mutated on its own: its file
FILES = {"law-ls": "law", "law-s25": "law", "law-s26": "law"}
EXCLUDED = [
    "core/ReplaceBinaryOperator_.*_(BitOr|BitAnd|BitXor|LShift|RShift|Pow|Mod|FloorDiv)",
    "core/ReplaceBinaryOperator_(BitOr|BitAnd|BitXor|LShift|RShift|Pow|Mod|FloorDiv)_.*",
    "core/ReplaceBinaryOperator_(Mul_Add|Add_Mul|Add_Div|Sub_Mul|Sub_Div|Mul_Sub|Div_Add|Div_Sub)",
    "core/ReplaceUnaryOperator_.*_(Not|Invert|UAdd)", "core/ReplaceUnaryOperator_(Not|Invert|UAdd)_.*",
    "core/RemoveDecorator", "core/ReplaceTrueWithFalse", "core/ReplaceFalseWithTrue",
]


def test_command(modules: list[str]) -> str:
    """The tests of ``modules``, the quick ones first (``-x`` stops at the first failure); numba's
    JIT off where a module is compiled into the kernels."""
    sys.path.insert(0, str(ROOT))
    from jsbadapt.kernel_cache import kernel_modules

    tests = sorted({t for m in modules for t in TESTS[m]}, key=lambda t: (t in SLOW, t))
    jit = "NUMBA_DISABLE_JIT=1" if {FILES.get(m, m) for m in modules} & kernel_modules() else "NUMBA_DISABLE_JIT=0"
    return f"env {jit} {sys.executable} -m pytest -x -q -p no:cacheprovider {' '.join(tests)}"


def in_scope(module: str, source: str) -> set[int]:
    """The lines of ``module`` (its source text) in the core: all, or those of its :data:`SCOPE`."""
    if module not in SCOPE:
        return set(range(1, source.count("\n") + 2))
    defs = [(node.name, node) for node in ast.parse(source).body if hasattr(node, "name")]
    defs += [(f"{name}.{n.name}", n) for name, node in defs if isinstance(node, ast.ClassDef)
             for n in node.body if hasattr(n, "name")]
    return {line for name, node in defs if name in SCOPE[module] for line in range(node.lineno, node.end_lineno + 1)}


def config(modules: list[str]) -> str:
    paths = ", ".join(f'"jsbadapt/{FILES.get(m, m)}.py"' for m in modules)
    excluded = ",\n  ".join(f'"{e}"' for e in EXCLUDED)
    return (f'[cosmic-ray]\nmodule-path = [{paths}]\ntimeout = 300.0\nexcluded-modules = []\n'
            f'test-command = "{test_command(modules)}"\n\n[cosmic-ray.distributor]\nname = "local"\n\n'
            f'[cosmic-ray.filters.operators-filter]\nexclude-operators = [\n  {excluded},\n]\n')


def sample(db: Path, n: int | None, seed: int, clone: Path, modules: list[str]) -> int:
    """Mark the mutants outside the core (of ``modules``) and all but ``n`` random ones of the rest
    as skipped; the number that will run."""
    chosen = {FILES.get(m, m): m for m in modules}
    with sqlite3.connect(db) as c:
        core = {}
        for (path,) in c.execute("select distinct module_path from mutation_specs"):
            core[path] = in_scope(chosen[Path(path).stem], (clone / path).read_text())
        filtered = {r[0] for r in c.execute("select job_id from work_results")}
        for job, path, row in c.execute("select job_id, module_path, start_pos_row from mutation_specs").fetchall():
            if row not in core[path] and job not in filtered:
                c.execute("insert into work_results (worker_outcome, output, test_outcome, diff, job_id) "
                          "values ('SKIPPED', 'outside the core', NULL, NULL, ?)", (job,))
        done = {r[0] for r in c.execute("select job_id from work_results")}
        # ordered by what each mutant is, not by its job id (a fresh uuid4 at every `cosmic-ray init`),
        # so that a seed draws the same mutants every time the sources are the same
        rows = c.execute("select job_id, module_path, operator_name, occurrence, start_pos_row, start_pos_col "
                         "from mutation_specs").fetchall()
        todo = [r[0] for r in sorted(rows, key=lambda r: r[1:]) if r[0] not in done]
        if n is not None and n < len(todo):
            random.Random(seed).shuffle(todo)
            for job in todo[n:]:
                c.execute("insert into work_results (worker_outcome, output, test_outcome, diff, job_id) "
                          "values ('SKIPPED', 'not in the sample', NULL, NULL, ?)", (job,))
            todo = todo[:n]
    return len(todo)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--modules", nargs="+", default=["command", "outputs", "model"], choices=sorted(TESTS))
    ap.add_argument("--sample", type=int, help="run this many mutants, drawn at random (default all)")
    ap.add_argument("--seed", type=int, default=2026)
    args = ap.parse_args()
    if len({FILES.get(m, m) for m in args.modules}) < len(args.modules):
        ap.error("law, law-ls, law-s25 and law-s26 mutate the same file: name one")
    out = ROOT / "runs" / "mutation"
    out.mkdir(parents=True, exist_ok=True)
    db = out / f"{'-'.join(args.modules)}.sqlite"
    db.unlink(missing_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        clone = Path(tmp) / "jsbadapt"
        subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True)
        (clone / "mutation.toml").write_text(config(args.modules))

        def cr(*argv):
            subprocess.run(list(argv), cwd=clone, check=True)

        # the unmutated sources must pass, or every mutant would count as killed
        baseline = subprocess.run(test_command(args.modules), shell=True, cwd=clone, capture_output=True, text=True)
        if baseline.returncode != 0:
            print(f"the tests fail on the unmutated sources (exit {baseline.returncode}): no mutant can be judged",
                  file=sys.stderr)
            print(baseline.stdout[-3000:], file=sys.stderr)
            return 1
        cr("cosmic-ray", "init", "mutation.toml", str(db))
        cr("cr-filter-operators", str(db), "mutation.toml")
        print(f"{sample(db, args.sample, args.seed, clone, args.modules)} mutants to run", flush=True)
        cr("cosmic-ray", "exec", "mutation.toml", str(db))
    with sqlite3.connect(db) as c:
        outcomes = dict(c.execute("select test_outcome, count(*) from work_results where test_outcome is not null "
                                  "group by 1").fetchall())
        survivors = c.execute("select diff from work_results where test_outcome = 'SURVIVED'").fetchall()
    run = sum(outcomes.values())
    killed = outcomes.get("KILLED", 0)
    for (diff,) in survivors:
        print(diff)
    print(f"{killed} of {run} mutants killed ({killed / max(run, 1):.1%}); {len(survivors)} survived "
          f"({', '.join(args.modules)}); session {db}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
