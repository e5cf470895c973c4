# SPDX-License-Identifier: MIT
"""Run the complete trial (assistance -> fall -> arrest -> recovery -> transfer) and plot it.

The paper's Fig. "fulltrial" on the simulated prototype (or on the robot of --robot FILE): the
whole scenario runs in C++ (GIL released) and comes back as numpy arrays; the figure is drawn
by dualmotor.plotting.

    python3 examples/python/complete_trial.py [--fast] [--out DIR] [--robot FILE]
"""
import os

import numpy as np

import dualmotor as dm
from _common import parse_args, plant


def main():
    args = parse_args(__doc__.splitlines()[0])
    scenario = dm.builtin_scenario("complete_trial")
    if args.fast:
        # A coarser physics step (still 10 steps per control period): same story, 4x faster.
        scenario.sim.physics_rate = 2500.0
    # The controller as the CLI runs it: the robot file's lift section with the compensator and
    # brake calibration identified on the robot's simulated plant (not the plant's own
    # parameters), on the plant of the file's sim section.
    robot = args.robot
    lift = dm.lift_config_for(scenario, dm.robot_identification(robot), robot=robot)
    runner = dm.ScenarioRunner(scenario, plant(robot, scenario), lift)
    runner.run()
    log = runner.log()
    runner.write_csv(os.path.join(args.out, "trial.csv"))

    t, mode = log["time"], log["mode"].astype(int)
    for m, name in enumerate(dm.reports.MODE_NAMES):
        if np.any(mode == m):
            print(f"{name:>13}: {np.count_nonzero(mode == m) * runner.dt:6.2f} s")
    fall = mode == int(dm.Mode.FALL_ARREST)
    if fall.any():
        i0 = np.argmax(fall)
        drop = log["x0"][i0] - log["x0"][fall].min()
        print(f"fall arrest from t = {t[i0]:.2f} s (v0 = {log['v0_measured'][i0]:.2f} m/s); "
              f"output stopped within {drop:.3f} m")
    assist = mode == int(dm.Mode.ASSISTANCE)
    if assist.any():
        err = np.abs(log["force_measured"][assist] - log["force_desired"][assist])
        print(f"assistance: mean |F - F_d| = {err.mean():.1f} N over {assist.sum()} periods")
    png = os.path.join(args.out, "trial.png")
    dm.plotting.plot_trial(log, png, title=f"complete trial (simulated robot {robot.name})")
    print(f"wrote {png}")


if __name__ == "__main__":
    main()
