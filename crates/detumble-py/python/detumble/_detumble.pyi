"""Type stubs of the compiled core (re-exported by ``detumble``). Units: SI, radians."""

from os import PathLike
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from ._result import RunResult

__version__: str
#: The window [s] of the time-averaged metrics (Table 5 rows 5 and 6), as ``detumble run``.
METRIC_WINDOW: List[float]

ArrayLike = npt.ArrayLike
Obs = Dict[str, Any]
#: ``controller(t [s], obs) -> commands`` of shape (2, 8) or (16,): joint torques [N m], drive forces [N].
Controller = Callable[[float, Obs], ArrayLike]
#: ``True`` (print on stderr) or ``progress(t [s], duration [s])``.
Progress = Union[bool, Callable[[float, float], Any], None]

class Scenario:
    """A validated, immutable detumbling scenario (``docs/scenarios.md``)."""

    @staticmethod
    def builtin(name: str) -> "Scenario":
        """The built-in scenario ``name`` (``"sim2_ppasmc"``, ``"sim2_smc"``, ...)."""
    @staticmethod
    def builtins() -> List[Tuple[str, str]]:
        """``[(name, description)]`` of the built-in scenarios."""
    @staticmethod
    def from_toml(path: Union[str, PathLike]) -> "Scenario":
        """A scenario from a TOML file; raises ``ScenarioError`` (``field``, ``line``)."""
    @staticmethod
    def from_str(text: str, source: str = "<string>") -> "Scenario":
        """A scenario from TOML text; ``source`` names it in errors."""
    def set(self, path: str, value: Any) -> "Scenario":
        """A validated copy with the field at the dotted ``path`` (the CLI's ``--set`` paths) set to
        ``value`` (bool, int, float, str, list or dict, in the field's unit)."""
    def get(self, path: str) -> Any:
        """The value at the dotted ``path`` (tables as dicts)."""
    def to_dict(self) -> Dict[str, Any]:
        """The whole resolved scenario as nested dicts."""
    def to_toml(self) -> str:
        """The fully resolved scenario as TOML text (every default written out)."""
    @property
    def name(self) -> str: ...
    @property
    def duration(self) -> float:
        """Simulated duration [s]."""
    @property
    def dt(self) -> float:
        """Plant step [s]."""
    @property
    def integrator(self) -> str:
        """``bdf_steady`` (the default), ``bdf3``, ``bdf2``, ``bdf4``, ``rosenbrock2``, ``linearly_implicit``, ``rk4`` or ``semi_implicit_euler``."""
    def __eq__(self, other: object) -> bool: ...

class Simulation:
    """A running simulation stepped at ``dt`` [s]; optionally a Python ``controller(t, obs)`` in
    place of the built-in SMC/PPASMC (sampled integrators only; see ``docs/python.md``)."""

    def __init__(self, scenario: Scenario, controller: Optional[Controller] = None) -> None: ...
    @property
    def t(self) -> float:
        """Simulated time [s]."""
    @property
    def steps(self) -> int:
        """Plant steps taken."""
    @property
    def dt(self) -> float:
        """Plant step [s]."""
    @property
    def scenario(self) -> Scenario: ...
    @property
    def controller(self) -> Optional[Controller]: ...
    def step(self, n: int = 1) -> None:
        """``n`` plant steps; raises ``DivergenceError`` (``quantity``, ``index``, ``time``)."""
    def advance_to(self, t: float) -> None:
        """Steps to time ``t`` [s] (nearest plant step); never backwards."""
    def run(self, progress: Progress = None) -> RunResult:
        """Runs from the current state to the scenario's end, recording."""
    def state(self) -> Dict[str, Any]:
        """The whole state as numpy copies (keys in ``docs/python.md``)."""
    def set_state(self, state: Dict[str, Any]) -> None:
        """Restores a state from ``state()`` exactly; ``ShapeError`` / ``InputError`` on bad input."""
    def observation(self) -> Obs:
        """What a controller would see now (the dict passed to a Python controller)."""

def run(scenario: Scenario, controller: Optional[Controller] = None, progress: Progress = None) -> RunResult:
    """A whole run with the GIL released; the same run and metrics as ``detumble run``."""

class Model:
    """A multibody tree from URDF: q = [x y z qw qx qy qz, joints], v = [omega_body, v_body, joints]."""

    @staticmethod
    def from_urdf(path: Union[str, PathLike], base: str = "free") -> "Model":
        """``base``: ``"free"`` (floating) or ``"fixed"``; raises ``ModelError``."""
    @staticmethod
    def from_urdf_str(text: str, base: str = "free") -> "Model": ...
    @property
    def name(self) -> str: ...
    @property
    def nq(self) -> int: ...
    @property
    def nv(self) -> int: ...
    @property
    def nb(self) -> int: ...
    @property
    def body_names(self) -> List[str]: ...
    @property
    def joints(self) -> List[Tuple[str, str, int, int, int, int]]:
        """Per body: (joint name, type, q index, v index, nq, nv)."""
    @property
    def total_mass(self) -> float:
        """[kg]"""
    def neutral(self) -> np.ndarray:
        """The neutral configuration, (nq,)."""
    def mass_matrix(self, q: ArrayLike) -> np.ndarray:
        """M(q), (nv, nv), symmetric."""
    def crba(self, q: ArrayLike) -> np.ndarray:
        """Same as ``mass_matrix``."""
    def bias(self, q: ArrayLike, v: ArrayLike) -> np.ndarray:
        """h(q, v) = C(q, v) v, (nv,) [N m; N]."""
    def rnea(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> np.ndarray:
        """tau = M a + h, (nv,) [N m; N]."""
    def aba(self, q: ArrayLike, v: ArrayLike, tau: ArrayLike) -> np.ndarray:
        """Accelerations dv/dt for forces tau, (nv,)."""
    def jacobian(self, q: ArrayLike, body: Union[str, int], frame: str = "world") -> np.ndarray:
        """(6, nv), rows [angular; linear]; ``frame``: ``"world"`` (about the origin) or ``"local"``."""
    def com(self, q: ArrayLike) -> np.ndarray:
        """Centre of mass, world, (3,) [m]."""
    def placement(self, q: ArrayLike, body: Union[str, int]) -> Tuple[np.ndarray, np.ndarray]:
        """World pose (R (3, 3), p (3,)) [-, m]."""
    def momentum(self, q: ArrayLike, v: ArrayLike) -> np.ndarray:
        """[angular; linear] momentum about the world origin, world axes, (6,)."""
    def kinetic_energy(self, q: ArrayLike, v: ArrayLike) -> float:
        """[J]"""

def sweep_plan(text: str, source: str, base_dir: str) -> dict[str, Any]:
    """Checks a sweep specification and every case; ``name``, ``cases``, ``columns``, ``header``, ``cases_csv``."""
    ...

def sweep_case(text: str, source: str, base_dir: str, case: int) -> dict[str, Any]:
    """Runs one case (GIL released): ``id``, ``status``, ``message``, ``wall_time`` [s], ``row``."""
    ...
