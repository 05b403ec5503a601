"""A Python controller in the loop: the SMC of examples/python/custom_controller.py against the
built-in SMC, the hold, and the controller's errors."""
import numpy as np
import pytest

import detumble
from conftest import short
from custom_controller import smc

# The Python SMC evaluates the same IEEE operations in the same order as the built-in law on the
# same inputs, so the records agree bit for bit in practice; 1e-9 relative to each channel's
# scale (floor 1 unit) is the bound and leaves room for a numpy build that fuses
# multiply-adds (one rounding per operation: ~1e-16 per step, far below 1e-9 over these runs).
TOL = 1e-9


def worst_difference(a, b):
    return max(np.max(np.abs(a.timeseries[c] - b.timeseries[c])) / max(1.0, np.max(np.abs(b.timeseries[c])))
               for c in b.timeseries)


@pytest.mark.parametrize("integrator,control_dt", [("rk4", 1e-3), ("semi_implicit_euler", 2e-3)])
def test_python_smc_matches_the_built_in_smc(integrator, control_dt):
    sc = short("sim2_smc", duration=6.0, sampled=True).set("integrator", integrator).set("control.dt", control_dt)
    ours = detumble.run(sc, controller=smc(sc))
    ref = detumble.run(sc)
    assert np.any(ref.timeseries["tip1_gap"] < 0), "no contact: the comparison would not cover it"
    assert worst_difference(ours, ref) <= TOL
    # a different law is told apart at once (the comparison can fail)
    sc2 = sc.set("control.smc_arm.k", 100.0)
    assert worst_difference(detumble.run(sc, controller=smc(sc2)), ref) > 1e-6


def test_controller_is_called_at_the_control_rate_with_a_hold():
    sc = short(duration=0.1, sampled=True).set("control.dt", 5e-3)
    calls = []

    def f(t, obs):
        calls.append(t)
        assert set(obs) >= {"q", "v", "reference", "error", "error_rate", "beta", "force_filtered", "tip_force",
                            "tip_normal_force", "tip_in_contact", "target_q", "target_v", "base_q", "base_v"}
        return np.zeros(16)

    sim = detumble.Simulation(sc, controller=f)
    sim.advance_to(0.1)
    assert len(calls) == 20
    np.testing.assert_allclose(np.diff(calls), 5e-3, atol=1e-12)
    # the held command is in the state between updates
    sim2 = detumble.Simulation(sc, controller=lambda t, obs: np.arange(16.0).reshape(2, 8))
    sim2.step(3)
    np.testing.assert_array_equal(sim2.state()["command"], np.arange(16.0).reshape(2, 8))
    assert sim2.controller is not None


def test_controller_errors():
    sc = short(duration=0.1, sampled=True)
    # wrong shape
    sim = detumble.Simulation(sc, controller=lambda t, obs: np.zeros(15))
    with pytest.raises(detumble.ShapeError):
        sim.step()
    # not numbers
    sim = detumble.Simulation(sc, controller=lambda t, obs: "no")
    with pytest.raises(detumble.DetumbleError):
        sim.step()

    # the controller's own exception comes back unchanged
    class Boom(Exception):
        pass

    def boom(t, obs):
        raise Boom("from the controller")

    with pytest.raises(Boom):
        detumble.Simulation(sc, controller=boom).step(2)
    with pytest.raises(Boom):
        detumble.run(sc, controller=boom)
    # a continuous integrator has no control period
    with pytest.raises(detumble.ScenarioError) as e:
        detumble.Simulation(short(), controller=lambda t, obs: np.zeros(16))
    assert e.value.field == "integrator"
    with pytest.raises(ValueError):
        detumble.Simulation(sc, controller=42)


def test_a_controller_calling_its_own_simulation_gets_an_error_not_a_deadlock():
    sc = short(duration=0.1, sampled=True)
    box = {}

    def f(t, obs):
        box["sim"].state()
        return np.zeros(16)

    box["sim"] = detumble.Simulation(sc, controller=f)
    with pytest.raises(RuntimeError, match="busy"):
        box["sim"].step()
