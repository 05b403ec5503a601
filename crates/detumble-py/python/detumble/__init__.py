"""detumble: contact detumbling of tumbling space debris, from Python.

A free-floating dual-arm space robot with deformable three-finger effectors presses its finger
tips on a spinning, nutating box target to slow it down, under SMC or PPASMC control. This
package is a thin layer over the ``detumble`` Rust crate:

* ``Scenario``: built-in, TOML file or text; ``set(path, value)`` with the CLI's ``--set`` paths;
* ``Simulation``: step by step (``step``, ``advance_to``), ``state``/``set_state``, an optional
  Python controller in the loop;
* ``run``: a whole run with the GIL released, returning a ``RunResult`` (time series with
  units, the paper's Table 5 metrics, ``to_pandas``);
* ``sweep``: a parameter sweep or Monte Carlo (the ``detumble sweep`` specification) on any
  executor (``concurrent.futures``, Dask), returning its results table;
* ``Model``: a multibody tree from URDF and its dynamics (``mass_matrix``, ``bias``, ``aba``,
  ``crba``, ``rnea``, ``jacobian``, ``com``) on numpy arrays.

Units are SI, angles in radians (channels and fields named ``*_deg`` in degrees). The whole API
is in ``docs/python.md``.
"""

from ._detumble import METRIC_WINDOW, Model, Scenario, Simulation, __version__, run
from ._errors import DetumbleError, DivergenceError, InputError, ModelError, ScenarioError, ShapeError
from ._result import RunResult
from ._sweep import run_case, sweep, sweep_plan

__all__ = [
    "Scenario",
    "Simulation",
    "run",
    "RunResult",
    "sweep",
    "sweep_plan",
    "run_case",
    "Model",
    "DetumbleError",
    "ScenarioError",
    "DivergenceError",
    "ShapeError",
    "InputError",
    "ModelError",
    "METRIC_WINDOW",
    "__version__",
]
