"""Shared fixtures: the repository root, the CLI binary, short scenarios."""
import os
import shutil
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
sys.path.insert(0, os.path.join(ROOT, "examples", "python"))


@pytest.fixture(scope="session")
def root():
    return ROOT


@pytest.fixture(scope="session")
def cli():
    """The `detumble` binary: $DETUMBLE_CLI, else target/release/detumble (built by
    tools/python-tests.sh)."""
    exe = os.environ.get("DETUMBLE_CLI") or os.path.join(ROOT, "target", "release", "detumble")
    if not (os.path.isfile(exe) or shutil.which(exe)):
        pytest.skip(f"no detumble CLI at {exe} (cargo build --release -p detumble-cli, or set DETUMBLE_CLI)")
    return exe


def short(name="sim2_ppasmc", duration=5.0, sampled=False):
    """A built-in scenario shortened to `duration` s, the tips on the faces from ~2.5 s."""
    import detumble

    sc = detumble.Scenario.builtin(name).set("duration", duration).set("effector.schedule", [0.0, 2.0])
    if sampled:
        sc = sc.set("integrator", "rk4").set("control.beta_estimate", "apparent")
    return sc
