"""Quick start: a scenario, a simulation stepped by hand, a whole run, the dynamics of a URDF.

Run from the repository root: python examples/python/quickstart.py
"""
import os

import numpy as np

import detumble

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# a built-in scenario, changed with the CLI's --set paths (each set returns a new Scenario)
sc = detumble.Scenario.builtin("sim2_ppasmc").set("contact.friction.mu", 0.2).set("duration", 60.0)
print(sc)
print("friction:", sc.get("contact.friction"))

# step by step
sim = detumble.Simulation(sc)
sim.advance_to(5.0)
st = sim.state()
print(f"t = {st['t']} s, target omega_body = {np.degrees(st['target_v'][:3])} deg/s")
sim.step(1000)
sim.set_state(st)  # back to t = 5 s, exactly
assert sim.t == st["t"]

# a whole run (GIL released), with its time series and the paper's Table 5 metrics
res = detumble.run(sc, progress=True)
w = res.timeseries["omega_y"]
print(f"omega_y: {w[0]:.3f} -> {w[-1]:.3f} {res.units['omega_y']} in {res.simulated_time} s "
      f"({res.wall_time:.2f} s wall)")
print("angular deceleration:", res.summary["angular_acceleration_y"], "deg/s^2")
try:
    df = res.to_pandas()
    print(df[["omega_x", "omega_y", "omega_z"]].describe().loc[["min", "max"]])
except ImportError:
    print("(pandas not installed: skipping to_pandas)")

# the dynamics of the anchors' 28-DOF dual arm
model = detumble.Model.from_urdf(os.path.join(ROOT, "models", "dual_arm.urdf"), base="free")
q = model.neutral()
v = np.zeros(model.nv)
M = model.mass_matrix(q)
a = model.aba(q, v, np.ones(model.nv))
print(model, "M symmetric:", np.allclose(M, M.T), "| M a = tau:", np.allclose(M @ a + model.bias(q, v), 1.0))
