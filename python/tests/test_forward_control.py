"""Robot.forward and Robot.control: the same numbers as `rps3 forward` / `rps3 control`
(timeseries.csv bit for bit, summary.json except this run's wall times), the error mapping
(JammingError for jamming, UnreachableError for the stroke, the CLI's messages), and the
missing-table errors."""

import csv
import json
import re

import numpy as np
import pytest

import rps3

# Run-dependent timings: everything else in summary.json must match.
TIMINGS = {"wall_time_s", "real_time_factor", "wall_s", "controller_ns_mean", "controller_ns_max"}


def strip_timings(v):
    if isinstance(v, dict):
        return {k: strip_timings(x) for k, x in v.items() if k not in TIMINGS}
    if isinstance(v, list):
        return [strip_timings(x) for x in v]
    return v


def same_as_csv(cols, path):
    """Every column of `cols` equals the CSV's, bit for bit (NaN for an empty cell)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    assert [k for k in cols if k not in ("summary", "laws")] == header
    for c, name in enumerate(header):
        cells = [r[c] for r in body]
        col = cols[name]
        if isinstance(col, list):
            assert col == cells, name
        else:
            want = np.array([float(v) if v else np.nan for v in cells])
            assert col.dtype == np.float64 and col.shape == (len(body),), name
            assert np.array_equal(col, want, equal_nan=True), name
    return len(body)


def regular_with(extra: str, coulomb: str = "0.12") -> str:
    text = rps3.Robot.preset("zhang2018-regular").to_toml()
    text = re.sub(r"(?m)^coulomb = .*$", f"coulomb = {coulomb}", text, count=1)
    return text + "\n" + extra + "\n"


FORWARD = '[forward]\nduration = 0.2\nsamples = 21\ndrive = "inverse"\nrtol = 1e-10'


def test_forward_equals_cli(cli, tmp_path):
    path = tmp_path / "fwd.toml"
    path.write_text(regular_with(FORWARD))
    out = tmp_path / "out"
    p = cli("forward", "--config", str(path), "--out", str(out))
    assert p.returncode == 0, p.stderr
    run = rps3.Robot.from_toml(path).forward()
    assert same_as_csv(run, out / "timeseries.csv") == 21
    summary = json.loads((out / "summary.json").read_text())
    assert strip_timings(run["summary"]) == strip_timings(summary)
    assert run["summary"]["failure"] is None
    # The inverse drive reproduces the trajectory: t at the output times, τ finite.
    assert np.allclose(run["t"], np.linspace(0.0, 0.2, 21), rtol=0, atol=1e-15)
    assert np.isfinite(run["tau_1"]).all()


def test_forward_stopping_early_returns_rows_or_raises(cli, tmp_path):
    # Constant forces push leg 3 out of a narrowed stroke (as tests/forward_cli.rs): exit 4 after
    # the rows computed; frictionless.
    text = regular_with(
        "[forward]\nduration = 0.5\nsamples = 51\ndrive = \"constant\"\n"
        "forces = [-607.0, 494.0, 481.0]\n"
        "start = { x = 0.0, z = 0.515, theta = 1.1344640137963142 }",
        coulomb="0.0",
    )
    text, n = re.subn(r"(?m)^stroke = .*$", "stroke = [-0.17, 0.12]", text, count=1)
    assert n == 1
    path = tmp_path / "stroke.toml"
    path.write_text(text)
    out = tmp_path / "out"
    p = cli("forward", "--config", str(path), "--out", str(out))
    assert p.returncode == 4, p.stderr
    robot = rps3.Robot.from_toml(path)
    run = robot.forward()
    rows = same_as_csv(run, out / "timeseries.csv")
    assert 1 <= rows < 51
    assert run["summary"]["failure"]["sample"] == rows
    assert run["summary"]["failure"]["jamming"] is False
    with pytest.raises(rps3.UnreachableError) as e:
        robot.forward(raise_on_error=True)
    assert str(e.value) in p.stderr, (str(e.value), p.stderr)
    assert "stroke" in str(e.value)


def test_forward_without_a_drive_raises_with_the_cli_message(cli, tmp_path):
    # Near the constraint singularity with μc = 0.3 the inverse model (the drive) has no friction
    # fixed point at t = 0: no row, the failure in the summary, or raised with the CLI's message.
    text = rps3.Robot.preset("zhang2018-near-singular").to_toml()
    text = re.sub(r"(?m)^coulomb = .*$", "coulomb = 0.3", text, count=1) + "\n" + FORWARD + "\n"
    path = tmp_path / "jam.toml"
    path.write_text(text)
    p = cli("forward", "--config", str(path), "--out", str(tmp_path / "out"))
    assert p.returncode == 4, p.stderr
    robot = rps3.Robot.from_toml(path)
    run = robot.forward()
    assert len(run["t"]) == 0
    assert run["summary"]["failure"]["sample"] == 0
    with pytest.raises(rps3.JammingError, match="no friction solution") as e:
        robot.forward(raise_on_error=True)
    assert str(e.value) in p.stderr, (str(e.value), p.stderr)


def test_forward_needs_its_table():
    with pytest.raises(rps3.ConfigError, match="forward"):
        rps3.Robot.preset("zhang2018-regular").forward()


def control_config(tmp_path, extra=""):
    # The regular preset without friction, its trajectory cut to 0.2 s (as tests/control_cli.rs).
    text = regular_with(extra, coulomb="0.0")
    text = re.sub(r"(?m)^viscous = .*$", "viscous = 0.0", text, count=1)
    text = re.sub(r"(?m)^duration = 1\.0", "duration = 0.2", text, count=1)
    path = tmp_path / "ctl.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("compare", [False, True])
def test_control_equals_cli(cli, tmp_path, compare):
    path = control_config(tmp_path)
    out = tmp_path / "out"
    args = ["control", "--config", str(path), "--out", str(out)] + (["--compare"] if compare else [])
    p = cli(*args)
    assert p.returncode == 0, p.stderr
    run = rps3.Robot.from_toml(path).control(compare=compare)
    n = same_as_csv(run, out / "timeseries.csv")
    assert n == len(run["t"]) > 100
    summary = json.loads((out / "summary.json").read_text())
    assert strip_timings(run["summary"]) == strip_timings(summary)
    if compare:
        assert set(run["laws"]) == set(summary["compare"])
        main = run["laws"][summary["feedforward"]]
        for k, col in main.items():
            if isinstance(col, list):
                assert col == run[k]
            else:
                assert np.array_equal(col, run[k], equal_nan=True), k
    else:
        assert "laws" not in run


def test_control_unstable_gains_are_a_config_error(cli, tmp_path):
    path = control_config(
        tmp_path, "[control]\nrate = 100.0\nkp = [4e6, 4e6, 4e6]\nkd = [0.0, 0.0, 0.0]"
    )
    p = cli("control", "--config", str(path), "--out", str(tmp_path / "out"))
    assert p.returncode == 3, p.stderr
    with pytest.raises(rps3.ConfigError, match="control.kp") as e:
        rps3.Robot.from_toml(path).control()
    assert "unstable" in str(e.value)


def test_control_failure_part_way_raises_its_class(cli, tmp_path):
    # A stroke the reference stays inside but PD alone (sagging under gravity and the load)
    # leaves (as tests/control_cli.rs): rows up to the failure, or UnreachableError with the
    # CLI's message.
    path = control_config(tmp_path, '[control]\nfeedforward = "none"')
    sim = rps3.Robot.from_toml(path).simulate()
    q = np.column_stack([sim[f"q{n}"] for n in (1, 2, 3)])
    lo, hi = np.nanmin(q) - 5e-4, np.nanmax(q) + 5e-4
    assert np.isfinite([lo, hi]).all()
    text, n = re.subn(r"(?m)^stroke = .*$", f"stroke = [{float(lo)!r}, {float(hi)!r}]", path.read_text(), count=1)
    assert n == 1
    path.write_text(text)
    p = cli("control", "--config", str(path), "--out", str(tmp_path / "out"))
    assert p.returncode == 4, p.stderr
    robot = rps3.Robot.from_toml(path)
    run = robot.control()
    assert "stroke" in run["summary"]["failure"]
    with pytest.raises(rps3.UnreachableError, match="stroke") as e:
        robot.control(raise_on_error=True)
    assert str(e.value) in p.stderr, (str(e.value), p.stderr)


def test_control_jamming_raises_jamming_error(cli, tmp_path):
    # Near the constraint singularity with μc = 0.3 the coupled feedforward has no friction
    # fixed point at the reference at t = 0: no row, or JammingError with the CLI's message.
    text = rps3.Robot.preset("zhang2018-near-singular").to_toml()
    text = re.sub(r"(?m)^coulomb = .*$", "coulomb = 0.3", text, count=1)
    text = re.sub(r"(?m)^duration = 1\.0", "duration = 0.2", text, count=1)
    path = tmp_path / "jam.toml"
    path.write_text(text)
    p = cli("control", "--config", str(path), "--out", str(tmp_path / "out"))
    assert p.returncode == 4, p.stderr
    robot = rps3.Robot.from_toml(path)
    assert "jamming" in robot.control()["summary"]["failure"]
    with pytest.raises(rps3.JammingError, match="friction jamming") as e:
        robot.control(raise_on_error=True)
    assert str(e.value) in p.stderr, (str(e.value), p.stderr)


def test_forward_singular_raises_singular_error(cli, tmp_path):
    # The paper's robot is singular along its whole trajectory: the first sample is not reached.
    text = rps3.Robot.preset("zhang2018").to_toml() + "\n" + FORWARD + "\n"
    path = tmp_path / "sing.toml"
    path.write_text(text)
    p = cli("forward", "--config", str(path), "--out", str(tmp_path / "out"))
    assert p.returncode == 4, p.stderr
    robot = rps3.Robot.from_toml(path)
    assert robot.forward()["summary"]["failure"]["sample"] == 0
    with pytest.raises(rps3.SingularError, match="singular") as e:
        robot.forward(raise_on_error=True)
    assert str(e.value) in p.stderr, (str(e.value), p.stderr)
