# SPDX-License-Identifier: MIT
"""Fall arrest over patient mass x desired deceleration, plotted against the theory
x = v^2 / (2 a) (paper Table "fall": detection at 0.90 m/s).

Each point is a whole simulated fall (C++, GIL released): the legs give way, the controller
detects the fall, brakes with tau_B = (r/R2) m (g + a_d) plus EM2 and EM1, and stops the body.

On another robot (--robot FILE) the controller, the plant and the brake calibration are the
file's; the masses stay the paper's (a mass beyond the robot's brake is refused, no point).

    python3 examples/python/fall_sweep.py [--fast] [--out DIR] [--robot FILE]
"""
import os

import numpy as np

import dualmotor as dm
from _common import parse_args, pyplot


def stopping_distance(scenario, mass, a_d, ident, robot):
    s = dm.Scenario.from_dict(scenario.to_dict())
    s.patient.mass = mass
    s.controller.fall_deceleration = a_d
    # The controller with the brake calibration identified on the simulated plant.
    lift = dm.lift_config_for(s, ident, robot=robot)
    log = dm.run_scenario(s, lift_config=lift, robot=robot)  # the plant: robot.sim
    arrest = log["mode"] == int(dm.Mode.FALL_ARREST)
    if not arrest.any():
        return np.nan, np.nan
    i0 = int(np.argmax(arrest))
    x = log["x0"][i0] - log["x0"][i0:].min()
    return x, abs(log["v0"][i0])


def main():
    args = parse_args(__doc__.splitlines()[0])
    scenario = dm.builtin_scenario("fall")
    masses = [60.0, 90.0, 113.0]
    decels = [1.0, 2.0, 3.0]
    if args.fast:
        scenario.sim.physics_rate = 2500.0
        masses, decels = [68.0, 113.0], [1.0, 2.0]
    # Cut the run a few seconds after the fall: the arrest is over by then.
    scenario.sim.duration = min(scenario.sim.duration, scenario.fall_time() + 3.0)
    scenario.events = [e for e in scenario.events if e.time <= scenario.sim.duration]
    last = scenario.phases[-1]
    last.duration = scenario.sim.duration - scenario.fall_time()
    scenario.phases = scenario.phases[:-1] + [last]
    ident = dm.robot_identification(args.robot)
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 5))
    print(f"{'mass [kg]':>9} {'a_d':>5} {'x [m]':>7} {'theory':>7}")
    for m in masses:
        xs = []
        for a in decels:
            x, v = stopping_distance(scenario, m, a, ident, args.robot)
            xs.append(x)
            print(f"{m:9.0f} {a:5.1f} {x:7.3f} {dm.fall_stopping_distance(0.9, a):7.3f}")
        ax.plot(decels, xs, "o-", label=f"{m:.0f} kg (simulated)")
    a = np.linspace(min(decels), max(decels), 100)
    ax.plot(a, dm.fall_stopping_distance(0.9, 1.0) / a, "k--", label="theory v^2/(2a), v = 0.9 m/s")
    ax.axhline(0.40, c="r", ls=":", label="requirement 0.40 m")
    ax.set_xlabel("desired deceleration a_d [m/s^2]")
    ax.set_ylabel("stopping distance [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    png = os.path.join(args.out, "fall_sweep.png")
    fig.savefig(png, dpi=110)
    print(f"wrote {png}")


if __name__ == "__main__":
    main()
