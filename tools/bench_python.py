#!/usr/bin/env python3
"""Benchmarks of the Python package (issue 12), side by side in one process and session:

1. a whole 900 s run: `detumble.run(sc)` against the CLI's `detumble run` (same scenario,
   --no-plots; the CLI also writes its CSV and JSON), each timed by wall clock, best of N,
   alternating so that both see the same machine load;
2. per-call cost of `Model.mass_matrix` / `Model.aba` on the 28-DOF `models/dual_arm.urdf`
   against `pin.crba` / `pin.aba` through Pinocchio's own Python bindings (best of 7 timeit
   rounds; the ratio detumble / Pinocchio);
3. the cost of a Python controller per control step: the built-in SMC against the same law in
   Python (examples/python/custom_controller.py), same scenario, per control update.

Usage: python tools/bench_python.py [--cli target/release/detumble] [--scenario sim2_ppasmc]
       [--repeat 3] [--json OUT.json]
Speed is measured here, never in the tests.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
import timeit

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "examples", "python"))

import detumble  # noqa: E402


def whole_run(cli, name, repeat):
    """Wall and CPU time (user + system; less sensitive to other load on a shared machine)."""
    import resource

    sc = detumble.Scenario.builtin(name)
    py_t, cli_t, py_cpu, cli_cpu = [], [], [], []
    with tempfile.TemporaryDirectory() as out:
        for _ in range(repeat):
            r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
            t0 = time.perf_counter()
            subprocess.run([cli, "run", name, "--no-plots", "--out", out], check=True, capture_output=True)
            cli_t.append(time.perf_counter() - t0)
            r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            cli_cpu.append(r1.ru_utime - r0.ru_utime + r1.ru_stime - r0.ru_stime)
            c0 = time.process_time()
            t0 = time.perf_counter()
            detumble.run(sc)
            py_t.append(time.perf_counter() - t0)
            py_cpu.append(time.process_time() - c0)
    return {"scenario": name, "simulated_s": sc.duration, "cli_wall_s": min(cli_t), "python_wall_s": min(py_t),
            "ratio_python_over_cli": min(py_t) / min(cli_t), "cli_cpu_s": min(cli_cpu), "python_cpu_s": min(py_cpu),
            "ratio_cpu": min(py_cpu) / min(cli_cpu), "cli_all": cli_t, "python_all": py_t}


def per_call():
    import pinocchio as pin

    path = os.path.join(ROOT, "models", "dual_arm.urdf")
    ours = detumble.Model.from_urdf(path, base="free")
    pm = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
    pm.gravity = pin.Motion.Zero()
    pd = pm.createData()
    rng = np.random.default_rng(1)
    q = ours.neutral()
    q[7:] = rng.uniform(-1, 1, ours.nq - 7)
    qp = np.r_[q[:3], q[4:7], q[3], q[7:]]  # same joint order; the quaternion scalar last
    v, tau = rng.normal(size=ours.nv), rng.normal(size=ours.nv)
    n = 20000
    best = lambda f: min(timeit.repeat(f, number=n, repeat=7)) / n * 1e6  # noqa: E731
    res = {
        "nv": ours.nv,
        "detumble_mass_matrix_us": best(lambda: ours.mass_matrix(q)),
        "pin_crba_us": best(lambda: pin.crba(pm, pd, qp)),
        "detumble_aba_us": best(lambda: ours.aba(q, v, tau)),
        "pin_aba_us": best(lambda: pin.aba(pm, pd, qp, v, tau)),
    }
    res["ratio_mass_matrix"] = res["detumble_mass_matrix_us"] / res["pin_crba_us"]
    res["ratio_aba"] = res["detumble_aba_us"] / res["pin_aba_us"]
    return res


def controller_cost(repeat):
    from custom_controller import scenario, smc

    sc = scenario(20.0)
    builtin, python = [], []
    for _ in range(repeat):
        builtin.append(detumble.run(sc).wall_time)
        python.append(detumble.run(sc, controller=smc(sc)).wall_time)
    updates = round(sc.duration / sc.get("control.dt"))
    per_step = (min(python) - min(builtin)) / updates * 1e6
    # the controller's own numpy code, called alone on a real observation: the rest of the
    # per-step cost is the hook (observation dict, GIL, call, commands back)
    sim = detumble.Simulation(sc)
    sim.advance_to(5.0)
    obs, f = sim.observation(), smc(sc)
    law = min(timeit.repeat(lambda: f(5.0, obs), number=5000, repeat=5)) / 5000 * 1e6
    observation = min(timeit.repeat(sim.observation, number=5000, repeat=5)) / 5000 * 1e6
    return {"scenario": "sim2_smc, rk4, 20 s", "control_updates": updates, "builtin_wall_s": min(builtin),
            "python_wall_s": min(python), "python_controller_us_per_step": per_step,
            "controller_law_alone_us": law, "observation_dict_us": observation, "hook_us_per_step": per_step - law}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cli", default=os.path.join(ROOT, "target", "release", "detumble"))
    ap.add_argument("--scenario", default="sim2_ppasmc")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json")
    ap.add_argument("--skip-run", action="store_true", help="skip the 900 s runs")
    a = ap.parse_args()
    out = {}
    out["per_call"] = per_call()
    pc = out["per_call"]
    print(f"per call, {pc['nv']}-DOF dual arm: mass_matrix {pc['detumble_mass_matrix_us']:.2f} us vs pin.crba "
          f"{pc['pin_crba_us']:.2f} us (ratio {pc['ratio_mass_matrix']:.2f}); aba {pc['detumble_aba_us']:.2f} us vs "
          f"pin.aba {pc['pin_aba_us']:.2f} us (ratio {pc['ratio_aba']:.2f})")
    out["controller"] = controller_cost(a.repeat)
    c = out["controller"]
    print(f"Python controller: {c['python_controller_us_per_step']:.1f} us per control step for the SMC of "
          f"examples/python/custom_controller.py: its numpy law {c['controller_law_alone_us']:.1f} us, the hook "
          f"(observation dict, call, commands back) {c['hook_us_per_step']:.1f} us, of which building the observation "
          f"dict {c['observation_dict_us']:.1f} us ({c['control_updates']} updates; "
          f"run {c['python_wall_s']:.2f} s vs built-in {c['builtin_wall_s']:.2f} s)")
    if not a.skip_run:
        out["whole_run"] = whole_run(a.cli, a.scenario, a.repeat)
        w = out["whole_run"]
        print(f"900 s run {w['scenario']}: detumble.run {w['python_wall_s']:.2f} s vs CLI {w['cli_wall_s']:.2f} s wall "
              f"(ratio {w['ratio_python_over_cli']:.3f}), CPU {w['python_cpu_s']:.2f} s vs {w['cli_cpu_s']:.2f} s "
              f"(ratio {w['ratio_cpu']:.3f}); best of {a.repeat}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=2)


if __name__ == "__main__":
    main()
