"""Error mapping: rps3.Error (a ValueError) and its subclasses, with the CLI's messages."""

import re

import numpy as np
import pytest

import rps3


def test_hierarchy():
    assert issubclass(rps3.Error, ValueError)
    for cls in [rps3.ConfigError, rps3.SingularError, rps3.UnreachableError, rps3.JammingError]:
        assert issubclass(cls, rps3.Error)
        assert cls.__module__ == "rps3"


def test_unknown_preset():
    with pytest.raises(rps3.ConfigError, match="no-such-robot: not a built-in robot"):
        rps3.Robot.preset("no-such-robot")


def test_config_error_carries_the_cli_message(cli, tmp_path):
    text = rps3.Robot.preset("zhang2018-regular").to_toml()
    bad = re.sub(r"(?m)^mass = .*$", "mass = -1.0", text, count=1)
    assert bad != text
    path = tmp_path / "bad.toml"
    path.write_text(bad)
    p = cli("check", "--config", str(path))
    assert p.returncode == 3
    with pytest.raises(rps3.ConfigError) as e:
        rps3.Robot.from_toml(path)
    msg = str(e.value)
    assert "mass" in msg and str(path) in msg
    assert msg in p.stderr, (msg, p.stderr)
    with pytest.raises(rps3.ConfigError, match="mass"):
        rps3.Robot.from_toml_str(bad, name="text")


def test_missing_file_and_bad_toml(tmp_path):
    with pytest.raises(rps3.ConfigError, match="cannot read"):
        rps3.Robot.from_toml(tmp_path / "absent.toml")
    with pytest.raises(rps3.ConfigError, match="mine"):
        rps3.Robot.from_toml_str("this is [not toml", name="mine")


def regular_state(robot):
    t = robot.trajectory()
    return t["X"][300], t["Xd"][300], t["Xdd"][300]


def test_singular_raises_or_marks():
    robot = rps3.Robot.preset("zhang2018")
    t = robot.trajectory()
    r = robot.inverse(t["X"][0], t["Xd"][0], t["Xdd"][0])
    assert r.status == "singular" and not r.ok
    assert np.isnan(r.tau).all() and np.isnan(r.tau_ideal).all()
    assert "singularity" in r.failures[0]
    with pytest.raises(rps3.SingularError, match="singularity"):
        robot.inverse(t["X"][0], t["Xd"][0], t["Xdd"][0], raise_on_error=True)
    with pytest.raises(rps3.SingularError, match=r"^sample 0: "):
        robot.inverse(t["X"], t["Xd"], t["Xdd"], raise_on_error=True)


def test_jamming_raises():
    robot = rps3.Robot.preset("zhang2018-near-singular")
    t = robot.trajectory()
    r = robot.inverse(t["X"], t["Xd"], t["Xdd"])
    first = next(i for i, s in enumerate(r.status) if s != "ok")
    assert r.status[first] in ("no_fixed_point", "not_found")
    with pytest.raises(rps3.JammingError, match=rf"^sample {first}: friction"):
        robot.inverse(t["X"], t["Xd"], t["Xdd"], raise_on_error=True)


def test_unreachable_and_stroke():
    robot = rps3.Robot.preset("zhang2018-regular")
    x, xd, xdd = regular_state(robot)
    far = x + np.array([0.0, 100.0, 0.0])
    text = robot.to_toml()
    # The preset's own stroke [-0.3, 0.3] m narrowed to one the state leaves.
    limited_text = re.sub(r"(?m)^stroke = .*$", "stroke = [0.0, 0.001]", text, count=1)
    assert limited_text != text
    limited = rps3.Robot.from_toml_str(limited_text)
    r = limited.inverse(x, xd, xdd)
    assert r.status == "stroke"
    with pytest.raises(rps3.UnreachableError, match="outside the stroke"):
        limited.inverse(x, xd, xdd, raise_on_error=True)
    # 100 m away: the preset refuses it by its stroke; without a stroke it is answered.
    assert robot.inverse(far).status == "stroke"
    unlimited = rps3.Robot.from_toml_str(re.sub(r"(?m)^stroke = .*$", "", text, count=1))
    r = unlimited.inverse(far)
    assert r.status in ("ok", "singular", "leg_length")
    with pytest.raises(rps3.UnreachableError):
        robot.fk([-10.0, -10.0, -10.0], guess=x)


def test_non_finite_input():
    robot = rps3.Robot.preset("zhang2018-regular")
    x, xd, xdd = regular_state(robot)
    r = robot.inverse(np.array([np.nan, 0.5, 1.1]))
    assert r.status == "non_finite"
    with pytest.raises(rps3.Error, match="non-finite"):
        robot.inverse([np.inf, 0.5, 1.1], raise_on_error=True)
    X = np.tile(x, (5, 1))
    X[3, 1] = np.nan
    r = robot.inverse(X, np.tile(xd, (5, 1)), np.tile(xdd, (5, 1)))
    assert r.status == ["ok", "ok", "ok", "non_finite", "ok"]
    assert list(r.failures) == [3]


def test_bad_coupling():
    robot = rps3.Robot.preset("zhang2018-regular")
    with pytest.raises(ValueError, match="coupling"):
        robot.inverse([0.0, 0.5, 1.1], coupling="sticky")


def test_no_trajectory():
    text = rps3.Robot.preset("zhang2018-regular").to_toml()
    cut = text[: text.index("[trajectory")]
    robot = rps3.Robot.from_toml_str(cut)
    with pytest.raises(rps3.ConfigError, match="trajectory"):
        robot.simulate()
    with pytest.raises(rps3.ConfigError, match="trajectory"):
        robot.trajectory()
