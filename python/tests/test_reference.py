"""Same numbers as the Rust API: Robot.inverse against the real-time solver called from Rust
(python/reference), Robot.simulate against the CLI's timeseries.csv, bit for bit."""

import csv

import numpy as np
import pytest

import rps3

PRESETS = ["zhang2018-regular", "zhang2018-regular-load-b", "zhang2018-near-singular", "zhang2018"]


def same(a, b):
    """Exactly equal, NaN where NaN (the 1e-15 requirement, met with no rounding at all)."""
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape
    assert np.array_equal(a, b, equal_nan=True), np.nanmax(np.abs(a - b))


@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize("coupling", ["coupled", "one-pass", "none"])
def test_batch_equals_rust(reference, preset, coupling):
    ref = reference(preset, coupling)
    robot = rps3.Robot.preset(preset)
    traj = robot.trajectory()
    same(traj["t"], ref["t"])
    for k in ["X", "Xd", "Xdd"]:
        same(traj[k], ref[k])
    r = robot.inverse(traj["X"], traj["Xd"], traj["Xdd"], coupling=coupling)
    assert r.status == ref["status"]
    bad = np.array([s != "ok" for s in ref["status"]])
    same(r.ok, ~bad)
    same(r.tau[~bad], ref["tau"][~bad])
    same(r.normals[~bad], ref["normals"][~bad])
    same(r.tau_ideal[~bad], ref["tau_ideal"][~bad])
    assert np.isnan(r.tau[bad]).all() and np.isnan(r.normals[bad]).all()
    assert sorted(r.failures) == list(np.flatnonzero(bad))


@pytest.mark.parametrize("preset", ["zhang2018-regular", "zhang2018-near-singular"])
def test_single_state_equals_batch(reference, preset):
    ref = reference(preset, "coupled")
    robot = rps3.Robot.preset(preset)
    n = len(ref["t"])
    for i in range(0, n, 37):
        r = robot.inverse(ref["X"][i], ref["Xd"][i], ref["Xdd"][i])
        assert r.status == ref["status"][i]
        assert r.tau.shape == (3,) and r.normals.shape == (9,)
        if r.ok:
            same(r.tau, ref["tau"][i])
            same(r.tau_ideal, ref["tau_ideal"][i])
            same(r.normals, ref["normals"][i])


def test_config_coupling_is_the_default(reference):
    robot = rps3.Robot.preset("zhang2018-regular")
    assert robot.coupling == "coupled"
    ref = reference("zhang2018-regular", "coupled")
    same(robot.inverse(ref["X"], ref["Xd"], ref["Xdd"]).tau, ref["tau"])


def test_friction_failure_keeps_tau_ideal(reference):
    # As timeseries.csv: a jamming sample still has its frictionless forces.
    robot = rps3.Robot.preset("zhang2018-near-singular")
    ref = reference("zhang2018-near-singular", "none")
    r = robot.inverse(ref["X"], ref["Xd"], ref["Xdd"])
    jam = np.array([s in ("no_fixed_point", "not_found") for s in r.status])
    assert jam.any()
    same(r.tau_ideal[jam], ref["tau_ideal"][jam])
    assert np.isnan(r.tau[jam]).all()


def read_timeseries(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


@pytest.mark.parametrize("preset", ["zhang2018-regular", "zhang2018-near-singular"])
def test_simulate_equals_cli_timeseries(cli, tmp_path, preset):
    out = tmp_path / "run"
    p = cli("simulate", "--config", preset, "--out", str(out))
    assert p.returncode in (0, 4), p.stderr
    header, rows = read_timeseries(out / "timeseries.csv")
    sim = rps3.Robot.preset(preset).simulate()
    assert [k for k in sim if k != "summary"] == header
    for c, name in enumerate(header):
        cells = [r[c] for r in rows]
        col = sim[name]
        if isinstance(col, list):
            assert col == cells, name
        else:
            same(col, [float(v) if v else np.nan for v in cells])
    import json

    summary = json.loads((out / "summary.json").read_text())
    assert sim["summary"] == summary


def test_to_toml_round_trip():
    for name, _ in rps3.presets():
        robot = rps3.Robot.preset(name)
        text = robot.to_toml()
        again = rps3.Robot.from_toml_str(text, name="round-trip")
        assert again.to_toml() == text
        assert again.name == robot.name


def test_from_toml_file(tmp_path, reference):
    path = tmp_path / "robot.toml"
    path.write_text(rps3.Robot.preset("zhang2018-regular").to_toml())
    robot = rps3.Robot.from_toml(path)
    ref = reference("zhang2018-regular", "coupled")
    same(robot.inverse(ref["X"], ref["Xd"], ref["Xdd"]).tau, ref["tau"])
