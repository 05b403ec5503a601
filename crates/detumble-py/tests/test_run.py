"""detumble.run: the whole run, its time series, metrics identical to the CLI's."""
import json
import math
import subprocess

import numpy as np
import pytest

import detumble
from conftest import short


def bitwise_equal(a, b, path="summary"):
    if isinstance(a, dict):
        assert a.keys() == b.keys(), path
        for k in a:
            bitwise_equal(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            bitwise_equal(x, y, f"{path}[{i}]")
    elif isinstance(a, float) or isinstance(b, float):
        x, y = float(a), float(b)
        assert (math.isnan(x) and math.isnan(y)) or np.float64(x).tobytes() == np.float64(y).tobytes(), (path, x, y)
    else:
        assert a == b, path


def test_run_matches_the_cli_bit_for_bit(cli, tmp_path):
    # the whole built-in SMC study (900 s): every Table 5 metric, including the 400-500 s window
    res = detumble.run(detumble.Scenario.builtin("sim2_smc"))
    subprocess.run([cli, "run", "sim2_smc", "--out", str(tmp_path), "--no-plots", "--timeseries", "both"],
                   check=True, capture_output=True)
    cli_summary = json.load(open(tmp_path / "sim2_smc" / "summary.json"))
    assert cli_summary["status"] == res.status
    # JSON null is NaN on the Python side
    bitwise_equal(res.summary, detumble._result._nan_for_none(cli_summary["summary"]))
    assert res.simulated_time == cli_summary["simulated_time"]
    # and the time series equal the CSV (written with round-trip precision from the full state)
    # at the recorder's precision: exactly for the float64 channels of the manifest, rounded to
    # float32 for the others (the recorder keeps those as f32, docs/outputs.md)
    manifest = json.load(open(tmp_path / "sim2_smc" / "manifest.json"))
    dtypes = {c["name"]: np.dtype(c["npz_dtype"]) for c in manifest["channels"]}
    with open(tmp_path / "sim2_smc" / "timeseries.csv") as f:
        header = [h.split(" [")[0] for h in f.readline().strip().split(",")]
    csv = np.loadtxt(tmp_path / "sim2_smc" / "timeseries.csv", delimiter=",", skiprows=1)
    assert header == list(res.timeseries) and csv.shape == (len(res), len(header))
    for k, name in enumerate(header):
        assert res.timeseries[name].dtype == np.float64, name
        np.testing.assert_array_equal(csv[:, k].astype(dtypes[name]).astype(np.float64), res.timeseries[name],
                                      err_msg=name)
    # and timeseries.npz (one line for numpy, one for pandas): every 4th record (25 Hz), the
    # same values, float64 where the manifest says so and rounded to float32 elsewhere
    npz = np.load(tmp_path / "sim2_smc" / "timeseries.npz")
    assert list(npz.keys()) == header == [c["name"] for c in manifest["channels"]]
    assert manifest["npz_dt"] == pytest.approx(0.04)
    for c in manifest["channels"]:
        name, dtype = c["name"], np.dtype(c["npz_dtype"])
        assert npz[name].dtype == dtype, name
        np.testing.assert_array_equal(npz[name], res.timeseries[name][::4].astype(dtype), err_msg=name)
    pd = pytest.importorskip("pandas")
    df = pd.DataFrame(dict(np.load(tmp_path / "sim2_smc" / "timeseries.npz")))
    assert list(df.columns) == header and len(df) == len(res.timeseries["t"][::4])


def test_run_with_overrides_matches_the_cli(cli, tmp_path):
    sc = detumble.Scenario.builtin("sim1_deformable").set("contact.friction.mu", 0.2).set("duration", 20)
    res = detumble.run(sc)
    subprocess.run([cli, "run", "sim1_deformable", "--set", "contact.friction.mu=0.2", "--set", "duration=20",
                    "--out", str(tmp_path), "--no-plots"], check=True, capture_output=True)
    cli_summary = json.load(open(tmp_path / "sim1_deformable" / "summary.json"))
    bitwise_equal(res.summary, detumble._result._nan_for_none(cli_summary["summary"]))


def test_timeseries_units_summary_and_pandas():
    sc = short(duration=4.0)
    res = detumble.run(sc)
    assert res.status == "duration" and res.error is None
    n = len(res)
    assert n == pytest.approx(sc.duration / sc.get("record_dt"), abs=1)
    assert res.units["omega_y"] == "deg/s" and res.units["t"] == "s" and res.units["arm1_Q1"] == "N m"
    assert set(res.units) == set(res.timeseries)
    for k, v in res.timeseries.items():
        assert v.shape == (n,) and v.dtype == np.float64, k
    assert np.all(np.diff(res.timeseries["t"]) > 0)
    assert np.isfinite(res.summary["first_contact"]) and 0.0 < res.summary["first_contact"] < 4.0
    assert len(res.summary["joint_error_mean_deg"]) == 7
    assert res.wall_time > 0 and res.simulated_time == pytest.approx(4.0)
    assert "RunResult(" in repr(res)
    pd = pytest.importorskip("pandas")
    df = res.to_pandas()
    assert isinstance(df, pd.DataFrame) and len(df) == n and df.index.name == "t"
    np.testing.assert_array_equal(df["omega_y"].to_numpy(), res.timeseries["omega_y"])
    assert df.attrs["units"]["omega_y"] == "deg/s"


def test_progress(capfd):
    seen = []
    detumble.run(short(duration=1.0), progress=lambda t, total: seen.append((t, total)))
    assert len(seen) > 10 and seen[-1][1] == 1.0 and all(a[0] < b[0] for a, b in zip(seen, seen[1:]))
    detumble.run(short(duration=1.0), progress=True)
    assert "100%" in capfd.readouterr().err
    # an exception in the callback stops the run and propagates
    def stop(t, total):
        if t > 0.2:
            raise KeyboardInterrupt
    with pytest.raises(KeyboardInterrupt):
        detumble.run(short(duration=1.0), progress=stop)


def test_simulation_run_continues_from_its_state():
    sc = short(duration=2.0)
    sim = detumble.Simulation(sc)
    sim.advance_to(1.0)
    res = sim.run()
    assert res.timeseries["t"][0] == pytest.approx(1.0) and res.simulated_time == pytest.approx(2.0)


def test_stop_rule():
    # a stop threshold above the initial rate stops at the first record
    res = detumble.run(short(duration=2.0).set("stop_omega_deg", 1e3))
    assert res.status == "detumbled" and len(res) == 1
