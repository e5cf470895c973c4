# SPDX-License-Identifier: MIT
"""Compare the five force controllers (paper Fig. controller a-e) on the get-up-and-go course.

Each controller runs the same course (same patient, same noise seed) in C++; the force error is
split at |v0| = 0.3 m/s as in the paper (standing/sitting vs walking) and plotted.

    python3 examples/python/compare_controllers.py [--fast] [--out DIR] [--robot FILE]
"""
import os

import numpy as np

import dualmotor as dm
from _common import parse_args, pyplot

CONTROLLERS = [dm.ForceAlgorithm.OPEN_LOOP, dm.ForceAlgorithm.FRICTION_COMP,
               dm.ForceAlgorithm.FRICTION_COMP_OFFSET, dm.ForceAlgorithm.PID,
               dm.ForceAlgorithm.DOB]


def main():
    args = parse_args(__doc__.splitlines()[0])
    course = dm.builtin_scenario("get_up_and_go")
    if args.fast:
        # Coarser physics (10 steps per control period) and a 1 m walk instead of 4 m.
        course.sim.physics_rate = 2500.0
        phases = course.phases
        for p in phases:
            if p.kind == dm.PhaseKind.WALK:
                p.distance = 1.0
        course.phases = phases
        course.sim.duration = sum(p.length() for p in phases)
    # The compensator's b, c, d and the brake calibration identified on the robot's simulated
    # plant (never the plant's own parameters), as in the paper and the CLI.
    robot = args.robot
    ident = dm.robot_identification(robot)
    plt = pyplot()
    fig, ax = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    rows = []
    for alg in CONTROLLERS:
        s = dm.Scenario.from_dict(course.to_dict())
        s.controller.algorithm = alg
        lift = dm.lift_config_for(s, ident, robot=robot)
        log = dm.run_scenario(s, lift_config=lift, robot=robot)  # the plant: robot.sim
        fast, slow = dm.reports.split_by_speed(log, 0.3)
        rows.append((alg, fast, slow))
        a = log["mode"] == int(dm.Mode.ASSISTANCE)
        err = np.where(a, log["force_measured"] - log["force_desired"], np.nan)
        ax[0].plot(log["time"], err, lw=0.7, label=dm.algorithm_label(alg))
        if alg == CONTROLLERS[0]:
            ax[1].plot(log["time"], log["v0"], "k", lw=0.8, label="output speed v0")
            ax[1].plot(log["time"], log["patient_yd"], lw=0.8, label="body speed")
    ax[0].set_ylabel("F_meas - F_d [N]")
    ax[0].legend(fontsize=8)
    ax[1].axhline(0.3, ls=":", c="gray")
    ax[1].axhline(-0.3, ls=":", c="gray")
    ax[1].set_ylabel("speed [m/s]")
    ax[1].set_xlabel("time [s]")
    ax[1].legend(fontsize=8)
    for a in ax:
        a.grid(True, alpha=0.3)
    fig.tight_layout()
    png = os.path.join(args.out, "controllers.png")
    fig.savefig(png, dpi=110)
    print(f"{'controller':<26}{'stand/sit [N]':>14}{'walking [N]':>13}")
    for alg, fast, slow in rows:
        print(f"{dm.algorithm_label(alg):<26}{fast:>14.1f}{slow:>13.1f}")
    print(f"wrote {png}")


if __name__ == "__main__":
    main()
