# SPDX-License-Identifier: MIT
"""Identify the EM2-line friction from a simulated speed sweep, fit the paper's tanh model and
use the fit in the friction-compensating controller (b).

The sweep runs on the simulated plant (whose "true" friction is a load-dependent LuGre model,
not the tanh model): EM2 holds constant output speeds under a constant strap load; the steady
torque minus the load's share is the friction. `fit_tanh_friction` (least squares) gives b, c, d;
the fitted model then replaces the preset in ForceControlConfig.friction.

On another robot (--robot FILE) the sweep runs on the file's simulated plant, at the output
speeds its HS line reaches (below 90 % of its loaded speed, as the CLI's identification).

    python3 examples/python/identify_friction.py [--fast] [--out DIR] [--robot FILE]
"""
import os

import numpy as np

import dualmotor as dm
from _common import parse_args, pyplot


def main():
    args = parse_args(__doc__.splitlines()[0])
    robot = args.robot
    params = robot.lift.actuator
    opts = dm.FrictionSweepOptions()
    if args.fast:
        opts.speeds = [0.01, 0.05, 0.15, 0.3]
        opts.loads = [100.0, 250.0]
        opts.settle, opts.average = 0.3, 0.2
    proto = dm.prototype_robot()
    proto.name, proto.notes = robot.name, robot.notes
    if robot != proto:  # another robot: the sweep the CLI's identification runs on it
        # The offset runs at the EM1 speed controller (c) runs at, on this actuator, and only
        # output speeds its HS line reaches.
        opts.em1_offset = dm.ForceControlConfig.preset(dm.ForceAlgorithm.FRICTION_COMP_OFFSET,
                                                       params).em1_offset_speed
        v_hs = 0.9 * dm.capabilities(params).hs_nominal_speed
        opts.speeds = [v for v in opts.speeds if v <= v_hs]
    sweep = dm.identify_friction(robot.sim, opts)
    pts = [p for p in sweep.points if not p.offset]
    w2 = np.array([p.w2 for p in pts])
    load = np.array([p.load for p in pts])
    tau = np.array([p.friction for p in pts])
    # Fit again from Python from the same points (the C++ sweep did it too, for all points).
    fit = dm.fit_tanh_friction(w2, load, tau, w_s=opts.w_s)
    if not fit.ok:
        raise SystemExit("the sweep does not determine b, c, d")
    f = fit.params
    print(f"fit (no offset runs): b = {f.b:.3g} +- {fit.std_error_b:.1g} N m s/rad, "
          f"c = {f.c:.3g} +- {fit.std_error_c:.1g} N m, d = {f.d:.3g} +- {fit.std_error_d:.1g} "
          f"N m/N, rms residual {fit.rms_residual:.2g} N m")

    # Use the fit: controller b (the robot's actuator) with the identified friction model.
    cfg = dm.ForceControlConfig.preset(dm.ForceAlgorithm.FRICTION_COMP, params)
    cfg.friction = f
    ctrl = dm.ForceController(cfg, params)
    out = ctrl.step(dm.ForceControlInput(force_desired=150.0, force_measured=150.0, v0=0.3,
                                         w2=0.3 * params.R2 / params.r), 0.004)
    print(f"controller b at 0.3 m/s, 150 N: tau2 = {out.em2_torque:.3f} N m "
          f"(friction part {out.friction_torque:.3f} N m)")

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 5))
    for L in sorted(set(np.round(load, -1))):
        sel = np.abs(load - L) < 15
        ax.plot(w2[sel], tau[sel], "o", label=f"measured, {L:.0f} N")
        w = np.linspace(w2.min(), w2.max(), 300)
        ax.plot(w, f.torque(w, L), "-", lw=1, label=f"fit, {L:.0f} N")
    ax.set_xlabel("EM2 speed w2 [rad/s]")
    ax.set_ylabel("friction torque at EM2 [N m]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    png = os.path.join(args.out, "friction_fit.png")
    fig.savefig(png, dpi=110)
    print(f"wrote {png}")


if __name__ == "__main__":
    main()
