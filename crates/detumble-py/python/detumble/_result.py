"""The result of a whole run (``detumble.run``, ``Simulation.run``)."""

import json
import math
from typing import Any, Dict, Optional

import numpy as np


def _nan_for_none(x: Any) -> Any:
    # the metrics are serialized as JSON, where NaN (e.g. "no contact") is null
    if x is None:
        return math.nan
    if isinstance(x, list):
        return [_nan_for_none(v) for v in x]
    if isinstance(x, dict):
        return {k: _nan_for_none(v) for k, v in x.items()}
    return x


class RunResult:
    """A finished (or diverged) run.

    Attributes:
        name: scenario name.
        timeseries: ``{channel: numpy array}``, float64, one sample per ``record_dt`` (channel
            ``"t"`` [s] is the time): the channels of a run folder's ``timeseries.npz`` (there
            float32 except time, positions and momentum, 25 Hz by default) and
            ``timeseries.csv`` (there with the unit in the heading); the units are also in its
            ``manifest.json``. The values are those the metrics are computed from: exact for
            the npz's float64 channels, rounded to float32 (about 7 digits) for the others, as
            the recorder keeps them (``timeseries.csv`` has full precision).
        units: ``{channel: unit}``, e.g. ``units["omega_y"] == "deg/s"``.
        summary: the metrics (paper Table 5 and more) as a dict, the ``summary`` of the CLI's
            ``summary.json``; NaN where the CLI writes null.
        status: ``"duration"``, ``"detumbled"``, ``"released"`` (the supervisor let go) or
            ``"diverged"``.
        error: the divergence message, or None.
        wall_time: wall-clock time of the simulation [s].
        simulated_time: simulated time reached [s].
    """

    def __init__(self, name: str, timeseries: Dict[str, np.ndarray], units: Dict[str, str], summary_json: str,
                 status: str, error: Optional[str], wall_time: float, simulated_time: float):
        self.name = name
        self.timeseries = timeseries
        self.units = units
        self.summary = _nan_for_none(json.loads(summary_json))
        self.status = status
        self.error = error
        self.wall_time = wall_time
        self.simulated_time = simulated_time

    def __len__(self) -> int:
        return len(self.timeseries["t"])

    def to_pandas(self):
        """The time series as a ``pandas.DataFrame`` indexed by ``t`` [s] (needs pandas);
        ``df.attrs["units"]`` holds the units."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("RunResult.to_pandas needs pandas: pip install pandas") from e
        df = pd.DataFrame({k: v for k, v in self.timeseries.items() if k != "t"},
                          index=pd.Index(self.timeseries["t"], name="t"))
        df.attrs["units"] = dict(self.units)
        return df

    def __repr__(self) -> str:
        return (f"RunResult(name={self.name!r}, status={self.status!r}, samples={len(self)}, "
                f"simulated_time={self.simulated_time} s, wall_time={self.wall_time:.3f} s)")
