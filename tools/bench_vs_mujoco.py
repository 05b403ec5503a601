#!/usr/bin/env python3
"""Time a 900 s detumbling run of detumble against MuJoCo stepping a comparable model, in one
invocation.

detumble: `detumble run sim2_smc --no-plots` (the paper robot, 22 DOF, six frictional tip
contacts, continuous control, recording at 100 Hz), wall time of the whole command: at the
default step (`bdf_steady`: BDF3 at 5 ms, 10 ms while the grip is steady; third order), and
at MuJoCo's 1 ms with the second-order BDF2 (`--set integrator="bdf2"`), so that the ratio is
given both per simulated second at each tool's step and at the same step count.

MuJoCo 4.0 (PyPI `mujoco`): `models/dual_arm_contact.xml`, the anchors' representative 28-DOF
dual-arm free-flyer with six sphere tips touching a free 500 kg box (it is NOT the paper
robot: same topology and DOF count, different dimensions, no controller). `mujoco.rollout`
steps it in C for N steps at 1 ms (Euler, and RK4), and the cost is extrapolated to 900 s
(900,000 steps). The rollouts are 50 steps long, each from the initial touching state, so the
six contacts stay active (an uncontrolled run lets the tips bounce away and steps get cheaper).
This compares simulation cost per simulated second on models of the same
size, not identical physics.

Usage: python tools/bench_vs_mujoco.py [--detumble target/release/detumble] [--steps 20000]
(re-runs itself with ~/.cache/detumble-venv's python if `mujoco` is missing).
"""
import argparse, os, subprocess, sys, tempfile, time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
try:
    import numpy as np
    import mujoco
    from mujoco import rollout
except ImportError:
    venv = os.path.expanduser("~/.cache/detumble-venv")
    py = os.path.join(venv, "bin", "python")
    if os.path.exists(py) and os.path.realpath(sys.prefix) != os.path.realpath(venv):
        os.execv(py, [py, os.path.abspath(__file__)] + sys.argv[1:])
    sys.exit("bench_vs_mujoco: needs `mujoco` (pip install mujoco==4.0.1)")


def mujoco_seconds_per_900s(xml, steps, integrator):
    m = mujoco.MjModel.from_xml_path(xml)
    m.opt.integrator = integrator
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    state = np.zeros(mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    mujoco.mj_getState(m, d, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    # short rollouts from the initial (touching) state, so the six contacts stay active as in a
    # detumbling run rather than bouncing apart in an uncontrolled one
    chunk = 50
    starts = np.repeat(state[None, :], max(1, steps // chunk), axis=0)
    rollout.rollout(m, d, starts[:4], nstep=chunk)  # warm
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        rollout.rollout(m, d, starts, nstep=chunk)
        best = min(best, time.perf_counter() - t0)
    steps = starts.shape[0] * chunk
    mujoco.mj_resetData(m, d)
    mujoco.mj_setState(m, d, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    mujoco.mj_forward(m, d)
    return best / steps * 900_000, d.ncon, m.nv


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--detumble", default=os.path.join(ROOT, "target", "release", "detumble"))
    ap.add_argument("--steps", type=int, default=20000)
    args = ap.parse_args()
    xml = os.path.join(ROOT, "models", "dual_arm_contact.xml")
    euler, ncon, nv = mujoco_seconds_per_900s(xml, args.steps, mujoco.mjtIntegrator.mjINT_EULER)
    rk4, _, _ = mujoco_seconds_per_900s(xml, args.steps // 4, mujoco.mjtIntegrator.mjINT_RK4)
    def ours(*extra):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            cmd = [args.detumble, "run", "sim2_smc", "--no-plots", "--out", tmp, *extra]
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            return time.perf_counter() - t0

    ours_default = ours()
    ours_1ms = ours("--set", 'integrator="bdf2"')
    print(f"mujoco {mujoco.__version__}: {os.path.basename(xml)} nv={nv}, {ncon} contacts at t=0, dt=1 ms")
    print(f"  mj_step Euler: {euler:6.1f} s per 900 s simulated (measured over {args.steps} steps, best of 3)")
    print(f"  mj_step RK4:   {rk4:6.1f} s per 900 s simulated (measured over {args.steps // 4} steps, best of 3)")
    print(f"detumble run sim2_smc (900 s, 22 DOF, 6 tip contacts, controllers, default outputs):")
    print(f"  default (bdf_steady): {ours_default:6.1f} s wall")
    print(f"  BDF2 at 1 ms:         {ours_1ms:6.1f} s wall")
    print(f"ratio detumble / MuJoCo Euler = {ours_default / euler:.2f} (default), {ours_1ms / euler:.2f} (BDF2, 1 ms); "
          f"/ MuJoCo RK4 = {ours_default / rk4:.2f}, {ours_1ms / rk4:.2f}")


if __name__ == "__main__":
    main()
