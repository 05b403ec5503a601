"""Sweeps and Monte Carlo from Python, on any executor (``docs/sweeps.md``).

``sweep(spec)`` runs every case of a sweep specification (the TOML format of
``detumble sweep``) and returns its results table: a pandas ``DataFrame`` when pandas is
installed, else a list of dicts. Cases run on ``executor`` when one is given: anything with
``map`` (``concurrent.futures.ProcessPoolExecutor``/``ThreadPoolExecutor``, a Dask
``distributed.Client``, whose ``map`` returns futures) or with ``submit``. Each case is one
call of ``run_case(text, source, base_dir, id)``, a plain module-level function, so that it
pickles. The rows are the same bytes as the CLI's ``results.csv``.
"""

from __future__ import annotations

import csv
import io
import os
from functools import partial
from typing import Any, Iterable

from . import _detumble

__all__ = ["sweep", "sweep_plan", "run_case"]


def _spec(spec: str | os.PathLike, base_dir: str | os.PathLike | None) -> tuple[str, str, str]:
    """(text, source, base_dir) of a spec given as a path or as TOML text."""
    if isinstance(spec, os.PathLike) or (isinstance(spec, str) and "\n" not in spec and os.path.isfile(spec)):
        path = os.fspath(spec)
        with open(path, encoding="utf-8") as f:
            text = f.read()
        base = os.fspath(base_dir) if base_dir is not None else (os.path.dirname(os.path.abspath(path)))
        return text, path, base
    if not isinstance(spec, str):
        raise TypeError(f"spec must be a path or TOML text, got {type(spec).__name__}")
    return spec, "<sweep spec>", os.fspath(base_dir) if base_dir is not None else os.getcwd()


def sweep_plan(spec: str | os.PathLike, base_dir: str | os.PathLike | None = None) -> dict[str, Any]:
    """Checks a specification and every case's scenario; returns ``name``, ``cases``,
    ``columns``, ``header`` and ``cases_csv``. Raises ``ScenarioError`` naming the field."""
    return _detumble.sweep_plan(*_spec(spec, base_dir))


def run_case(text: str, source: str, base_dir: str, case: int) -> dict[str, Any]:
    """Runs one case (GIL released): ``id``, ``status``, ``message``, ``wall_time`` [s], ``row``."""
    return _detumble.sweep_case(text, source, base_dir, case)


def _results(executor: Any, fn, ids: Iterable[int]) -> list[dict[str, Any]]:
    if executor is None:
        return [fn(i) for i in ids]
    if hasattr(executor, "map"):
        out = list(executor.map(fn, list(ids)))
    elif hasattr(executor, "submit"):
        out = [executor.submit(fn, i) for i in ids]
    else:
        raise TypeError("executor must have map or submit (concurrent.futures, dask.distributed.Client)")
    # concurrent.futures' map yields results; Dask's map and every submit give futures
    return [r.result() if hasattr(r, "result") and not isinstance(r, dict) else r for r in out]


def sweep(
    spec: str | os.PathLike,
    executor: Any = None,
    *,
    base_dir: str | os.PathLike | None = None,
    cases: Iterable[int] | None = None,
    as_pandas: bool | None = None,
):
    """Runs the sweep ``spec`` (a path or TOML text; a base scenario file is found relative to
    the spec's folder, or ``base_dir``) and returns its results: one row per case with its id,
    values, status, simulated time, message and metrics. ``cases`` picks a subset of ids;
    ``as_pandas`` forces (True) or avoids (False) a DataFrame (default: when pandas imports).
    Failed cases are rows with status ``diverged`` or ``error``; nothing raises for them."""
    text, source, base = _spec(spec, base_dir)
    plan = _detumble.sweep_plan(text, source, base)
    ids = list(range(plan["cases"])) if cases is None else [int(i) for i in cases]
    for i in ids:
        if not 0 <= i < plan["cases"]:
            raise IndexError(f"case {i}: the sweep has {plan['cases']} cases")
    rows = _results(executor, partial(run_case, text, source, base), ids)
    rows.sort(key=lambda r: r["id"])
    table = plan["header"] + "\n" + "".join(r["row"] + "\n" for r in rows)
    if as_pandas is not False:
        try:
            import pandas as pd
        except ImportError:
            if as_pandas:
                raise
        else:
            df = pd.read_csv(io.StringIO(table), keep_default_na=False, na_values=["NaN"])
            df.attrs["results_csv"] = table
            df.attrs["wall_time"] = {r["id"]: r["wall_time"] for r in rows}
            return df
    out = []
    for rec in csv.DictReader(io.StringIO(table)):
        d: dict[str, Any] = {}
        for k, v in rec.items():
            try:
                d[k] = float(v) if k not in ("status", "message") and v != "" else v
            except ValueError:
                d[k] = v
        d["id"] = int(rec["id"])
        out.append(d)
    return out
