"""Shapes and dtypes: (3,) and (N, 3) in, the documented shapes out; anything else is a
ValueError or TypeError, never a crash."""

import numpy as np
import pytest

import rps3


@pytest.fixture(scope="module")
def robot():
    return rps3.Robot.preset("zhang2018-regular")


@pytest.fixture(scope="module")
def traj(robot):
    return robot.trajectory()


def test_single_shapes(robot, traj):
    r = robot.inverse(traj["X"][10], traj["Xd"][10], traj["Xdd"][10])
    assert r.tau.shape == (3,) and r.tau_ideal.shape == (3,) and r.normals.shape == (9,)
    assert r.tau.dtype == np.float64
    assert r.status == "ok" and r.ok is True and isinstance(r.iterations, int)
    assert r.failures == {}
    assert "ok" in repr(r)


def test_batch_shapes(robot, traj):
    r = robot.inverse(traj["X"], traj["Xd"], traj["Xdd"])
    n = len(traj["t"])
    assert r.tau.shape == (n, 3) and r.tau_ideal.shape == (n, 3) and r.normals.shape == (n, 9)
    assert r.tau.flags.c_contiguous and r.normals.flags.c_contiguous
    assert len(r.status) == n and r.ok.shape == (n,) and r.ok.dtype == np.bool_
    assert r.iterations.shape == (n,)
    assert (r.iterations > 0).all()
    assert f"samples={n}" in repr(r)


def test_empty_batch(robot):
    r = robot.inverse(np.zeros((0, 3)))
    assert r.tau.shape == (0, 3) and r.normals.shape == (0, 9) and r.status == []


def test_defaults_are_rest(robot, traj):
    x = traj["X"][5]
    a = robot.inverse(x)
    b = robot.inverse(x, np.zeros(3), np.zeros(3))
    assert np.array_equal(a.tau, b.tau)


def test_layouts_and_sequences(robot, traj):
    X, Xd, Xdd = traj["X"], traj["Xd"], traj["Xdd"]
    ref = robot.inverse(X, Xd, Xdd)
    f = robot.inverse(np.asfortranarray(X), np.asfortranarray(Xd), np.asfortranarray(Xdd))
    assert np.array_equal(f.tau, ref.tau)
    wide = np.zeros((len(X), 6))
    wide[:, ::2] = X
    s = robot.inverse(wide[:, ::2], Xd, Xdd)
    assert np.array_equal(s.tau, ref.tau)
    lst = robot.inverse(X.tolist(), Xd.tolist(), Xdd.tolist())
    assert np.array_equal(lst.tau, ref.tau)
    one = robot.inverse(list(X[7]), tuple(Xd[7]), Xdd[7])
    assert np.array_equal(one.tau, ref.tau[7])


@pytest.mark.parametrize(
    "bad",
    [np.zeros(4), np.zeros((5, 2)), np.zeros((2, 3, 3)), np.zeros(()), [1.0, 2.0], [[1.0, 2.0, 3.0], [1.0]]],
)
def test_bad_shapes(robot, bad):
    with pytest.raises(ValueError):
        robot.inverse(bad)


@pytest.mark.parametrize(
    "bad",
    [np.zeros(3, dtype=np.float32), np.zeros(3, dtype=np.int64), np.zeros((4, 3), dtype=complex),
     np.array(["a", "b", "c"]), "abc", None, 3.0, {"x": 1}],
)
def test_bad_types(robot, bad):
    with pytest.raises(TypeError):
        robot.inverse(bad)


def test_mismatched_rates(robot, traj):
    with pytest.raises(ValueError, match="Xd"):
        robot.inverse(traj["X"], traj["Xd"][:-1], traj["Xdd"])
    with pytest.raises(ValueError, match="Xdd"):
        robot.inverse(traj["X"][0], traj["Xd"][0], traj["Xdd"][:2])
    with pytest.raises(TypeError, match="Xd"):
        robot.inverse(traj["X"][0], np.zeros(3, dtype=np.int32))


def test_fk(robot, traj):
    x = traj["X"][100]
    ik = robot.check(x)
    q = ik["legs"]["q"]
    modes = robot.fk(q)
    assert modes.ndim == 2 and modes.shape[1] == 3 and len(modes) >= 1
    assert np.min(np.abs(modes - x).max(axis=1)) < 1e-9
    near = robot.fk(q, guess=x)
    assert near.shape == (3,) and np.abs(near - x).max() < 1e-9
    assert robot.fk([-10.0, -10.0, -10.0]).shape == (0, 3)
    with pytest.raises(ValueError):
        robot.fk(np.zeros((2, 3)))
    with pytest.raises(TypeError):
        robot.fk(np.zeros(3, dtype=int))


def test_check(robot, traj):
    d = robot.check(traj["X"][0])
    assert d["singular"] is False and d["margin"] > 0
    assert d["legs"]["rho"].shape == (3,)
    assert d["type_ii"]["singular_values"].shape == (3,)
    assert d["reaction_rank"] == 42
    assert "regular" in d["report"] or d["report"]
    s = rps3.Robot.preset("zhang2018")
    d = s.check(s.trajectory()["X"][0])
    assert d["singular"] is True and d["type_ii"]["singular"] is True
    assert d["constraint"]["rank"] == 2
    with pytest.raises(ValueError):
        robot.check(np.zeros((2, 3)))


def test_properties(robot):
    assert robot.name == "zhang2018-regular"
    assert [c for c, _ in robot.coordinates] == ["x", "z", "theta"]
    assert "zhang2018-regular" in repr(robot)
    assert ("zhang2018-regular" in dict(rps3.presets()))


def test_load_argument(robot, traj):
    X, Xd, Xdd = traj["X"], traj["Xd"], traj["Xdd"]
    ref = robot.inverse(X, Xd, Xdd)
    text = robot.to_toml()
    # The config's own load given explicitly: the same numbers.
    import re

    def vec(key):
        m = re.search(rf"(?m)^{key} = \[([^\]]*)\]", text[text.index("[load]"):])
        return [float(v) for v in m.group(1).split(",")]

    w = np.array(vec("force") + vec("moment"))
    same = robot.inverse(X, Xd, Xdd, load=w)
    assert np.array_equal(same.tau, ref.tau)
    per = robot.inverse(X, Xd, Xdd, load=np.tile(w, (len(X), 1)))
    assert np.array_equal(per.tau, ref.tau)
    heavier = w + np.array([0.0, 0.0, -50.0, 0.0, 0.0, 0.0])
    h = robot.inverse(X[3], Xd[3], Xdd[3], load=heavier)
    assert np.abs(h.tau_ideal - ref.tau_ideal[3]).max() > 1.0
    hb = robot.inverse(X, Xd, Xdd, load=np.tile(heavier, (len(X), 1)))
    assert np.array_equal(hb.tau[3], h.tau)
    with pytest.raises(ValueError, match="load"):
        robot.inverse(X, Xd, Xdd, load=np.zeros((2, 6)))
    with pytest.raises(ValueError, match="load"):
        robot.inverse(X[0], load=np.zeros(3))
    with pytest.raises(ValueError, match="load"):
        robot.inverse(X[0], load=np.zeros((1, 6)))
    with pytest.raises(TypeError, match="load"):
        robot.inverse(X[0], load=np.zeros(6, dtype=np.int8))
    r = robot.inverse(X[0], load=[np.inf, 0, 0, 0, 0, 0])
    assert r.status == "non_finite"


def test_fk_all(robot, traj):
    x = traj["X"][100]
    q = robot.check(x)["legs"]["q"]
    modes = robot.fk_all(q)
    assert len(modes) >= 1
    for m in modes:
        assert m["pose"].shape == (6,) and m["rotation"].shape == (3, 3)
        assert m["joints"].shape == (3, 3) and m["leg_angles"].shape == (3,)
        assert m["residual"] < 1e-9 and isinstance(m["label"], str)
        r = m["rotation"]
        assert np.abs(r @ r.T - np.eye(3)).max() < 1e-12
    # The task-coordinate mode X = (x, z, θ) is among them (θ = π/2 − pitch).
    xz_theta = [np.array([m["pose"][0], m["pose"][2], np.pi / 2 - m["pose"][4]]) for m in modes]
    assert min(np.abs(p - x).max() for p in xz_theta) < 1e-9
    with pytest.raises(rps3.UnreachableError):
        robot.fk_all([np.nan, 0.0, 0.0])
    with pytest.raises(ValueError):
        robot.fk_all(np.zeros((2, 3)))
