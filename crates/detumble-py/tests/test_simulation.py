"""Simulation: stepping, the state round trip, observations, divergence and shape errors."""
import numpy as np
import pytest

import detumble
from conftest import short
from detumble import DivergenceError, InputError, ShapeError


def same(a, b):
    """Bitwise equality of two state dicts (NaN-safe)."""
    assert a.keys() == b.keys()
    for k in a:
        x, y = np.asarray(a[k]), np.asarray(b[k])
        assert x.shape == y.shape, k
        if x.dtype.kind == "f":
            assert np.array_equal(x.view(np.uint64), y.view(np.uint64)), k
        else:
            assert np.array_equal(x, y), k


def test_step_and_advance_to():
    sim = detumble.Simulation(short())
    assert sim.t == 0.0 and sim.steps == 0
    sim.step()
    sim.step(9)
    assert sim.steps == 10 and sim.t == pytest.approx(10 * sim.dt, abs=0)
    sim.advance_to(0.5)
    assert sim.steps == round(0.5 / sim.dt)
    with pytest.raises(ValueError):
        sim.advance_to(0.1)
    assert "Simulation(" in repr(sim) and sim.scenario.name == "sim2_ppasmc"


@pytest.mark.parametrize("integrator", ["rk4", "bdf2"])
def test_state_round_trip_is_exact(integrator):
    sc = short(sampled=(integrator == "rk4"))
    sim = detumble.Simulation(sc)
    sim.advance_to(3.0)  # in contact: contact memory and impedance are part of the state
    st = sim.state()
    assert np.any(st["contact_impact_speed"] != 0.0)
    assert st["robot_q"].shape == (23,) and st["robot_v"].shape == (22,)
    assert st["reference"].shape == (2, 8, 3)
    # state -> set_state -> state: exact
    other = detumble.Simulation(sc)
    other.set_state(st)
    same(other.state(), st)
    # the copies are copies
    mine = other.state()
    mine["robot_q"][0] += 1.0
    assert other.state()["robot_q"][0] == st["robot_q"][0]
    # runs on from the restored state are repeatable, bit for bit
    other.step(400)
    a = other.state()
    sim.set_state(st)
    sim.step(400)
    same(sim.state(), a)
    if integrator == "rk4":
        # no multistep history: the restored run is the original run
        fresh = detumble.Simulation(sc)
        fresh.advance_to(3.0 + 400 * sc.dt)
        same(fresh.state(), a)


def test_set_state_rejects_wrong_shapes_and_values():
    sim = detumble.Simulation(short())
    sim.step(5)
    st = sim.state()
    bad = dict(st, robot_q=st["robot_q"][:-1])
    with pytest.raises(ShapeError) as e:
        sim.set_state(bad)
    assert e.value.quantity == "robot_q"
    with pytest.raises(ShapeError):
        sim.set_state(dict(st, command=np.zeros((8, 2))))
    with pytest.raises(InputError):
        sim.set_state(dict(st, target_v=np.full(6, np.nan)))
    with pytest.raises(InputError):
        sim.set_state({k: v for k, v in st.items() if k != "t"})
    with pytest.raises(detumble.DetumbleError):
        sim.set_state(dict(st, t=st["t"] + 1.0))  # t must be steps * dt
    same(sim.state(), st)  # unchanged by the failed calls
    # lists are accepted as well as arrays
    sim.set_state(dict(st, target_v=list(st["target_v"])))
    same(sim.state(), st)


def test_observation():
    sim = detumble.Simulation(short())
    sim.advance_to(3.0)
    o = sim.observation()
    assert o["q"].shape == (2, 8) and o["tip_force"].shape == (6, 3)
    assert o["tip_in_contact"].dtype == bool and o["target_q"].shape == (7,)
    np.testing.assert_array_equal(o["error"], o["reference"][:, :, 0] - o["q"])
    assert np.all(o["beta"] > 0)


def test_divergence_raises_with_location():
    # a controller that returns NaN: the command guard stops the step
    sc = short(sampled=True)
    sim = detumble.Simulation(sc, controller=lambda t, obs: np.full((2, 8), np.nan if t > 0.0505 else 0.0))
    with pytest.raises(DivergenceError) as e:
        sim.advance_to(1.0)
    err = e.value
    assert err.quantity == "robot.command" and err.index == 0
    assert err.time == pytest.approx(0.051, abs=1e-9)
    assert np.isnan(err.value)
    assert isinstance(err, RuntimeError)
    # and detumble.run hands back what was recorded
    with pytest.raises(DivergenceError) as e:
        detumble.run(sc, controller=lambda t, obs: np.full(16, np.inf if t > 0.5005 else 0.0))
    r = e.value.result
    assert r.status == "diverged" and 0.4 < r.timeseries["t"][-1] <= 0.5 + 1e-9


def test_a_huge_command_diverges_the_dynamics():
    # the actuator limits (control.limits) clip any command; lifted to the largest a scenario
    # takes (1e12), the command reaches the plant at 1e12 N m
    sc = (short(sampled=True).set("control.limits.joint_torque", [1e12] * 7)
          .set("control.limits.drive_force", 1e12))
    sim = detumble.Simulation(sc, controller=lambda t, obs: np.full((2, 8), 1e308))
    with pytest.raises(DivergenceError) as e:
        sim.advance_to(1.0)
    assert e.value.quantity in ("robot.q", "robot.v", "target.q", "target.v", "mass_matrix")


def test_the_actuator_limits_clip_a_huge_command():
    # the default limits hold the same command to the drives' torques: no divergence in 0.2 s
    sim = detumble.Simulation(short(sampled=True), controller=lambda t, obs: np.full((2, 8), 1e308))
    sim.advance_to(0.2)
    st = sim.state()
    assert np.all(np.isfinite(st["robot_q"])) and np.all(np.isfinite(st["robot_v"]))


def test_docstrings_carry_units():
    for obj in (detumble.Scenario, detumble.Simulation, detumble.Model, detumble.run, detumble.RunResult):
        assert obj.__doc__ and len(obj.__doc__) > 80, obj
    assert "[s]" in detumble.Simulation.advance_to.__doc__
    assert "[N m" in detumble.Simulation.__doc__ and "[rad" in detumble.Model.__doc__
    assert "[m]" in detumble.Model.com.__doc__
