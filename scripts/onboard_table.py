"""Fly every maneuver `jsbadapt onboard` wrote for each aircraft named, at each of its conditions, with
`jsbadapt fly`'s default law (the least-squares law; or the paper's) from its default start, and print
the README's table per aircraft (markdown).

    python scripts/onboard_table.py f15 A4 T38      # aircraft found on the search path (./aircraft/...)
    python scripts/onboard_table.py --adaptation lyapunov f15 A4 T38
"""

import argparse
import math

from jsbadapt import params
from jsbadapt.aircraft import CONTROL_SIGN_NAMES, load_aircraft
from jsbadapt.case import law_for
from jsbadapt.kernels import DEPARTURE_REASONS, GROUND_CONTACT
from jsbadapt.maneuvers import aircraft_maneuvers
from jsbadapt.onboarding import authority
from jsbadapt.runner import Case, fly


def main(names, adaptation: str) -> None:
    for name in names:
        ac = load_aircraft(name)
        law = law_for(name, False, {"adaptation": adaptation})
        unknown = [n for n in CONTROL_SIGN_NAMES if ac.control_signs and ac.control_signs.get(n) is None]
        signs = "refused" if not ac.control_signs else "derived" + (f" without {', '.join(unknown)}" if unknown else "")
        print(f"\n**{ac.name}** ({', '.join(ac.units)} surfaces; [control_signs] {signs})\n")
        print("| condition | trim | fit R^2 (min) | authority | maneuver | e_max (deg) | u_max | law |")
        print("| --- | --- | --- | --- | --- | --- | --- | --- |")
        for fc in ac.flight_conditions:
            ps = params.load(ac.params_path(fc))
            auth = authority(ps, ac)
            r2 = min(e["R2"] for e in ps.identification["equations"].values())
            for kind in ("fig1", "fig3"):
                path = aircraft_maneuvers(ac.directory)[f"{kind}-{fc}"]
                _, s = fly(Case(aircraft=str(ac.directory), fc=fc, maneuver=str(path), law=law))
                e = ", ".join(f"{v:.3g}" for v in s["e_max_deg"])
                if s["diverged"] and s["reason"] == DEPARTURE_REASONS[GROUND_CONTACT]:
                    # the maneuver's path, not the law's tracking: its errors up to the contact say how the law did
                    e = f"ground contact at {s['diverged_at_s']:.1f} s (the maneuver's path; e_max {e} until then)"
                elif s["diverged"]:
                    e = f"diverged at {s['diverged_at_s']:.1f} s ({s['reason']})"
                # summary.json's u_max_deg is degrees of the surface's units: a normalised one's back to them
                u = ", ".join(f"{v:.3g} deg" if unit == "rad" else f"{math.radians(v):.3g} norm"
                              for v, unit in zip(s["u_max_deg"], ac.units))
                flown = (f"{'least-squares' if law.adaptation == 'ls' else 'paper'}'s, wuh(0) {s['initial_wu_fraction']:g}, "
                         f"projection {'on' if s['projection'] else 'off'}")
                print(f"| {fc} | M {ps.fc.mach:g}, {ps.fc.altitude_ft:g} ft, alpha0 {ps.fc.alpha0_deg:.2f} deg, "
                      f"throttle {ps.throttle:.2f} | {r2:.4f} | p {math.degrees(auth['p_full_rad_s']):.0f} deg/s, "
                      f"qdot {math.degrees(auth['qdot_full_rad_s2']):.0f} deg/s^2 | {kind} | {e} | {u} | {flown} |")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("aircraft", nargs="+")
    parser.add_argument("--adaptation", choices=("lyapunov", "ls"), default=None,
                        help="the law (default: jsbadapt fly's on JSBSim, the least-squares law)")
    args = parser.parse_args()
    main(args.aircraft, args.adaptation)
