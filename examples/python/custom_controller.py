"""A controller of your own in the loop: the built-in SMC re-implemented in Python.

detumble calls ``controller(t, obs)`` at the control rate (every ``control.dt`` s, zero-order
hold) with what a real controller measures and the guidance layer's references; it returns
the 16 commands (2 arms x [7 joint torques N m, drive force N]). This one is the library's
sliding-mode law (docs/control.md), ``s = lambda e + e_dot``,
``Q = beta (x_r_ddot + lambda e_dot + k s + epsilon sw(s))``, and reproduces the built-in
SMC's records (checked to 1e-9 by the tests; in practice bit for bit).

Run: python examples/python/custom_controller.py [duration_s]
"""
import sys

import numpy as np

import detumble


def smc(scenario):
    """The scenario's SMC gains as a controller ``f(t, obs) -> (2, 8) commands``."""
    gains = [scenario.get("control.law.arm")] * 7 + [scenario.get("control.law.claw")]
    lam, k, eps = (np.array([g[n] for g in gains]) for n in ("lambda", "k", "epsilon"))
    sign = np.array([g["switching"]["kind"] == "sign" for g in gains])
    layer = np.array([g["switching"].get("layer", 1.0) for g in gains])

    def controller(t, obs):
        e, e_dot, xr_ddot = obs["error"], obs["error_rate"], obs["reference"][:, :, 2]
        s = lam * e + e_dot  # sliding variable, per arm and coordinate
        sw = np.where(sign, np.sign(s), np.clip(s / layer, -1.0, 1.0))
        return obs["beta"] * (xr_ddot + lam * e_dot + k * s + eps * sw)

    return controller


def scenario(duration=20.0):
    """Simulation 2's SMC under a sampled integrator (the controller runs at 1 kHz with a hold)."""
    return (detumble.Scenario.builtin("sim2_smc")
            .set("integrator", "rk4")
            .set("control.beta_estimate", "apparent")
            .set("effector.schedule", [0.0, 2.0])  # tips on the faces within ~3 s
            .set("duration", duration))


if __name__ == "__main__":
    sc = scenario(float(sys.argv[1]) if len(sys.argv) > 1 else 20.0)
    ours = detumble.run(sc, controller=smc(sc))
    ref = detumble.run(sc)
    worst = max(np.max(np.abs(ours.timeseries[c] - ref.timeseries[c])) / max(1.0, np.max(np.abs(ref.timeseries[c])))
                for c in ref.timeseries)
    print(f"{sc.name}: {len(ref)} records over {sc.duration} s; Python SMC vs built-in SMC, "
          f"largest difference {worst:.3e} (relative to each channel's scale, floor 1)")
    print(f"wall time: Python controller {ours.wall_time:.2f} s, built-in {ref.wall_time:.2f} s")
    assert worst <= 1e-9, worst
