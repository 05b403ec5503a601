"""The exceptions raised by detumble. All derive from ``DetumbleError``."""

from typing import Optional, Sequence, Union


class DetumbleError(Exception):
    """Base class of every error detumble raises."""


class ScenarioError(DetumbleError, ValueError):
    """A scenario could not be read or is invalid.

    ``field``: the dotted path of the field at fault (``"contact.friction.mu"``; empty for
    syntax errors); ``line``: the 1-based line in the TOML text, when the value was written
    there; ``source``: where it came from (a file path, ``built-in scenario 'NAME'`` or
    ``--set KEY=VALUE``), when known.
    """

    def __init__(
        self,
        message: str,
        field: Optional[str] = None,
        line: Optional[int] = None,
        source: Optional[str] = None,
    ):
        super().__init__(message)
        self.field = field
        self.line = line
        self.source = source


class DivergenceError(DetumbleError, RuntimeError):
    """A run diverged: a state or command became NaN/infinite, or the mass matrix singular.

    ``quantity`` (``"robot.q"``, ``"robot.v"``, ``"target.q"``, ``"target.v"``,
    ``"robot.command"``, ``"mass_matrix"``), ``index`` (first bad entry), ``time`` [s] and
    ``value``; ``result``: the ``RunResult`` up to the failure (``detumble.run`` only).
    """

    def __init__(self, message: str, quantity: Optional[str] = None, index: Optional[int] = None,
                 time: Optional[float] = None, value: Optional[float] = None):
        super().__init__(message)
        self.quantity = quantity
        self.index = index
        self.time = time
        self.value = value
        self.result = None


class ShapeError(DetumbleError, ValueError):
    """An array has the wrong shape: ``quantity``, ``expected`` and ``found`` (lengths or shapes)."""

    def __init__(self, message: str, quantity: Optional[str] = None,
                 expected: Union[int, Sequence[int], None] = None, found: Union[int, Sequence[int], None] = None):
        super().__init__(message)
        self.quantity = quantity
        self.expected = expected
        self.found = found


class InputError(DetumbleError, ValueError):
    """An input value is not acceptable (NaN/infinite, non-unit quaternion, not a number):
    ``quantity`` and ``index``."""

    def __init__(self, message: str, quantity: Optional[str] = None, index: Optional[int] = None):
        super().__init__(message)
        self.quantity = quantity
        self.index = index


class ModelError(DetumbleError, ValueError):
    """A model (URDF) could not be built: ``element`` names the link, joint or line at fault."""

    def __init__(self, message: str, element: Optional[str] = None):
        super().__init__(message)
        self.element = element
