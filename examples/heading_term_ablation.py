"""Why the tracker's base law differs from the paper's print: Scenario 2 under four variants.

Runs Scenario 2 (Table 2's initial error, and a second one ahead of the reference) with

1. the paper's surface s2 (sigma = sgn(y_e), linear lateral term), jointly solved;
2. the same with heavy selective damping of M's weak direction (the fix EQUATIONS.md suggests);
3. sigma = 1 (the heading term that keeps its sign), linear lateral term;
4. this library's default: sigma = 1, bounded lateral term (tanh band), reverse-speed limit;

and prints the acceptance figures of each. Usage:
``python examples/heading_term_ablation.py [--dt 0.001]``.
"""

from __future__ import annotations

import argparse
import math

from wmm_pin.experiments import experiment_from_dict, run_experiment

VARIANTS = {
    "paper sgn(y_e), as printed": {"heading_term": "paper", "lateral_band": math.inf},
    "paper sgn(y_e) + damping": {
        "heading_term": "paper",
        "lateral_band": math.inf,
        "gamma_0": 0.5,
        "gamma_y": 3.0,
        "authority": 1.0,
        "damping": 1.0,
    },
    "sigma = 1, linear lateral term": {"lateral_band": math.inf, "gamma_y": 3.0},
    "default (sigma = 1, tanh band)": {},
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dt", type=float, default=1e-3, help="simulation step [s]")
    args = parser.parse_args()
    header = f"{'variant':<34}{'initial error':<20}{'1 cm [s]':>9}{'1 mm [s]':>9}"
    header += f"{'|phi_e| max':>12}{'|w| max':>9}{'TV ratio':>9}{'final EE [m]':>14}"
    print(header)
    for name, gains in VARIANTS.items():
        for error in ((-0.2, -0.6, 0.0), (0.3, -0.4, 0.2)):
            exp = experiment_from_dict(
                {
                    "scenario": {"name": "2", "initial_error": list(error)},
                    "gains": dict(gains),
                    "sim": {"dt": args.dt},
                }
            )
            m = run_experiment(exp).metrics
            t1cm = "never" if m["time_to_1cm_s"] is None else f"{m['time_to_1cm_s']:.2f}"
            t1mm = "never" if m["time_to_1mm_s"] is None else f"{m['time_to_1mm_s']:.2f}"
            print(
                f"{name:<34}{str(error):<20}{t1cm:>9}{t1mm:>9}{m['max_heading_error_rad']:>12.2f}"
                f"{m['peak_w']:>9.2f}{m['tv_w_over_tv_wd']:>9.2f}{m['final_ee_error_m']:>14.2e}"
            )
    print("acceptance: 1 cm < 6 s, 1 mm before the motion ends (10.69 s), |phi_e| < pi/2,")
    print("            |w| < 3 rad/s, TV ratio < 5, final EE error < 1e-3 m")


if __name__ == "__main__":
    main()
