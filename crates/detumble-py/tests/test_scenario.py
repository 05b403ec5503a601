"""Scenario: construction, --set paths, resolved TOML, located errors."""
import math
import os

import pytest

import detumble
from detumble import Scenario, ScenarioError


def test_builtins_load_and_list():
    names = dict(Scenario.builtins())
    assert {"sim2_ppasmc", "sim2_smc", "sim1_deformable"} <= set(names)
    for n in names:
        sc = Scenario.builtin(n)
        assert sc.name == n
        assert sc.duration > 0 and sc.dt > 0


def test_from_toml_equals_builtin(root):
    a = Scenario.from_toml(os.path.join(root, "crates", "detumble", "scenarios", "sim2_smc.toml"))
    assert a == Scenario.builtin("sim2_smc")
    assert a.get("control.kind") == "smc"


def test_set_returns_a_new_validated_scenario():
    sc = Scenario.builtin("sim2_ppasmc")
    sc2 = sc.set("contact.friction.mu", 0.2)
    assert sc2.get("contact.friction.mu") == 0.2
    assert sc.get("contact.friction.mu") != 0.2  # the original is unchanged
    assert sc2.get("contact.friction.law") == sc.get("contact.friction.law")
    assert sc.set("duration", 12).duration == 12.0  # an int for a float field
    assert sc.set("control.kind", "smc").get("control.kind") == "smc"
    assert sc.set("effector.schedule", [1.0, 3.0]).get("effector.schedule") == [1.0, 3.0]
    assert sc.set("stop_omega_deg", 0.5).get("stop_omega_deg") == 0.5


def test_to_toml_is_fully_resolved_and_round_trips():
    sc = Scenario.builtin("sim2_smc").set("contact.friction.mu", 0.25)
    text = sc.to_toml()
    # every default written out, e.g. the gains the file leaves implicit
    assert "[control.law.arm]" in text and "lambda" in text
    back = Scenario.from_str(text)
    assert back == sc
    assert back.to_toml() == text


def test_get_and_to_dict():
    sc = Scenario.builtin("sim2_smc")
    g = sc.get("control.smc_arm")
    assert set(g) >= {"lambda", "k", "epsilon", "switching"}
    assert sc.get("control.law.arm") == g  # the old spelling reads the new field
    d = sc.to_dict()
    assert d["control"]["law"]["arm"] == g
    assert math.isclose(sc.get("dt"), sc.dt)
    with pytest.raises(ScenarioError) as e:
        sc.get("control.nope")
    assert e.value.field == "control.nope"


def test_unknown_builtin():
    with pytest.raises(ScenarioError) as e:
        Scenario.builtin("sim9")
    assert e.value.field == "name"
    assert "sim2_ppasmc" in str(e.value)


def test_syntax_error_has_line():
    text = 'name = "x"\nduration = 10.0\ndt = = 1e-3\n'
    with pytest.raises(ScenarioError) as e:
        Scenario.from_str(text, source="bad.toml")
    assert e.value.line == 3
    assert e.value.source == "bad.toml" and e.value.field == ""
    assert str(e.value).startswith("bad.toml:3: ")
    assert isinstance(e.value, ValueError) and isinstance(e.value, detumble.DetumbleError)


def test_unknown_field_has_line():
    with pytest.raises(ScenarioError) as e:
        Scenario.from_str('name = "x"\n\n[contact]\nfrobnicate = 1\n')
    assert e.value.line == 4
    assert "frobnicate" in str(e.value)


def test_invalid_value_names_the_field():
    with pytest.raises(ScenarioError) as e:
        Scenario.builtin("sim2_ppasmc").set("dt", -1.0)
    assert e.value.field is not None and "dt" in e.value.field
    # every table is checked when the scenario is read, used by the run or not
    with pytest.raises(ScenarioError) as e:
        detumble.Simulation(Scenario.builtin("sim2_smc").set("control.smc_arm.lambda", 0.0))
    assert e.value.field.endswith(".lambda") and "must be positive" in str(e.value)


def test_bad_set_values():
    sc = Scenario.builtin("sim2_ppasmc")
    with pytest.raises(ScenarioError):
        sc.set("control.kind", "pid")
    with pytest.raises(ScenarioError):
        sc.set("duration.x", 1.0)  # not a table
    with pytest.raises(TypeError):
        sc.set("duration", object())


def test_missing_file():
    with pytest.raises(ScenarioError) as e:
        Scenario.from_toml("/nonexistent/scenario.toml")
    assert "nonexistent" in str(e.value)
