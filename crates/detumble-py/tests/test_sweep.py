"""Sweeps from Python: the same rows as the CLI's results.csv, on no executor, a process pool
and a Dask LocalCluster (bound to 127.0.0.1); failed cases are rows; bad specs raise
ScenarioError naming the field before anything runs."""
import concurrent.futures
import os
import subprocess

import pytest

import detumble

SPEC = """
name = "pysweep"
base = "sim2_smc"
set = ["duration=1.0", "effector.schedule=[0.0, 0.5]", "record_dt=0.05"]
seed = 3
draws = 2
window = [0.5, 1.0]
metrics = ["final_omega", "contact_duty"]

[[axis]]
path = "contact.friction.mu"
values = [0.05, 0.2]

[[dispersion]]
path = "target.omega_deg"
kind = "unit_vector"
low = 5.0
high = 10.0
"""


def table(df):
    return df.attrs["results_csv"]


def test_serial_equals_the_cli(tmp_path, cli):
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    df = detumble.sweep(spec)
    assert list(df["id"]) == [0, 1, 2, 3]
    assert set(df["status"]) == {"duration"}
    assert list(df["contact.friction.mu"]) == [0.05, 0.05, 0.2, 0.2]
    out = tmp_path / "out"
    r = subprocess.run([cli, "sweep", str(spec), "--out", str(out), "--jobs", "2", "--no-plots"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert (out / "pysweep" / "results.csv").read_text() == table(df)


def test_process_pool_gives_the_same_table(tmp_path):
    serial = detumble.sweep(SPEC, as_pandas=True)
    with concurrent.futures.ProcessPoolExecutor(max_workers=2) as pool:
        pooled = detumble.sweep(SPEC, executor=pool)
    assert table(pooled) == table(serial)


def test_dask_local_cluster_gives_the_same_table():
    distributed = pytest.importorskip("dask.distributed")
    serial = detumble.sweep(SPEC)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None,
                                  processes=True) as cluster, distributed.Client(cluster) as client:
        dasked = detumble.sweep(SPEC, executor=client)
    assert table(dasked) == table(serial)


def test_without_pandas_rows_are_dicts():
    rows = detumble.sweep(SPEC, cases=[1, 2], as_pandas=False)
    assert [r["id"] for r in rows] == [1, 2]
    assert rows[0]["status"] == "duration"
    assert isinstance(rows[0]["final_omega"], float)


def test_bad_spec_raises_before_running():
    bad = SPEC.replace('path = "contact.friction.mu"', 'path = "contact.friction.muu"')
    with pytest.raises(detumble.ScenarioError) as e:
        detumble.sweep(bad)
    assert "sweep.axis[0]" in str(e.value)
    with pytest.raises(detumble.ScenarioError) as e:
        detumble.sweep_plan(SPEC.replace("low = 5.0", "low = 50.0"))
    assert "sweep.dispersion[0].high" in str(e.value)
