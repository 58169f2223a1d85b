"""Robot.identify: the same numbers as `rps3 identify` (identification.json and identified.toml
from the same measurements, given as arrays or as the CSV path), the error mapping of every
bad-data path (ConfigError for an invalid file or array, exit 3; IdentificationError for data
that cannot support the fit, exit 4; the CLI's messages), and wrong shapes and dtypes."""

import json
import re

import numpy as np
import pytest

import rps3

# The regular preset on a motion that excites every joint (all three coordinates moving, every
# leg reversing; as tests/identify_cli.rs), 2 s at 1 kHz.
EXCITING = """[trajectory]
duration = 2.0
samples = 2001
x = { amplitude = 0.01, frequency = 1.0 }
z = { offset = 0.505, amplitude = 0.02, frequency = 0.7, phase = 1.5707963267948966 }
theta = { offset = 1.1344640137963142, amplitude = 0.1, frequency = 0.5 }
"""


def exciting_text() -> str:
    text = rps3.Robot.preset("zhang2018-regular").to_toml()
    return text[: text.index("[trajectory]")] + EXCITING


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    """(config path, robot, t, q, tau): coupled drive forces along the exciting motion from
    `simulate`, with seeded Gaussian noise (τ σ = 0.5 N, q σ = 1e-6 m), written as a CSV with
    round-trip floats as well."""
    d = tmp_path_factory.mktemp("identify")
    cfg = d / "exciting.toml"
    cfg.write_text(exciting_text())
    robot = rps3.Robot.from_toml(cfg)
    sim = robot.simulate()
    rng = np.random.default_rng(5)
    t = sim["t"].copy()
    q = np.column_stack([sim[f"q{n}"] for n in (1, 2, 3)]) + 1e-6 * rng.standard_normal((len(t), 3))
    tau = np.column_stack([sim[f"tau_{n}"] for n in (1, 2, 3)]) + 0.5 * rng.standard_normal(
        (len(t), 3)
    )
    return cfg, robot, t, q, tau


def write_csv(path, t, q, tau):
    lines = ["t,q1,q2,q3,tau_1,tau_2,tau_3"]
    for i in range(len(t)):
        lines.append(",".join(repr(float(v)) for v in [t[i], *q[i], *tau[i]]))
    path.write_text("\n".join(lines) + "\n")
    return path


def run_cli(cli, cfg, csv, out, *extra):
    return cli("identify", "--config", str(cfg), "--data", str(csv), "--out", str(out), *extra)


@pytest.mark.parametrize("params", ["friction", "friction+payload"])
def test_identify_equals_cli(cli, setup, tmp_path, params):
    cfg, robot, t, q, tau = setup
    csv = write_csv(tmp_path / "meas.csv", t, q, tau)
    out = tmp_path / "out"
    p = run_cli(cli, cfg, csv, out, "--params", params)
    assert p.returncode == 0, p.stderr
    want = json.loads((out / "identification.json").read_text())
    for got in (robot.identify(t, q, tau, params=params), robot.identify(str(csv), params=params)):
        assert {k: got[k] for k in want} == want  # every key, every number bit for bit
        assert got["identified_toml"] == (out / "identified.toml").read_text()
        assert got["table"] in p.stdout
    got = robot.identify(csv, params=params)  # a pathlib.Path too
    assert {k: got[k] for k in want} == want
    names = [e["name"] for e in got["parameters"]]
    assert names[:6] == [
        f"friction.{c}.{k}"
        for k in ("coulomb", "viscous")
        for c in ("prismatic", "revolute", "spherical")
    ]
    assert ("platform.mass" in names) == (params == "friction+payload")


def test_identify_returns_the_fit(setup):
    cfg, robot, t, q, tau = setup
    r = robot.identify(t, q, tau)
    m = r["samples_used"]
    assert r["t_used"].shape == (m,) and r["tau_model"].shape == (m, 3)
    for k in ("X", "Xd", "Xdd", "tau_measured"):
        assert r[k].shape == (m, 3) and r[k].dtype == np.float64
    # The samples fitted are rows of the input, their residual is the reported RMS.
    idx = np.searchsorted(t, r["t_used"])
    assert np.array_equal(t[idx], r["t_used"])
    assert np.array_equal(r["tau_measured"], tau[idx])
    rms = np.sqrt(np.mean((r["tau_measured"] - r["tau_model"]) ** 2, axis=0))
    assert np.allclose(rms, r["residual_rms"], rtol=1e-12, atol=0)
    # Noise σ = 0.5 N injected: the residual RMS is close to it.
    assert all(0.4 < x < 0.6 for x in r["residual_rms"]), r["residual_rms"]
    # The identified robot is the identified.toml config, with the estimates.
    ident = r["robot"]
    assert isinstance(ident, rps3.Robot)
    back = rps3.Robot.from_toml_str(r["identified_toml"])
    assert back.to_toml() == ident.to_toml()
    mu = re.search(r"(?m)^\[friction\.revolute\]\s*\ncoulomb = (\S+)", ident.to_toml())
    assert r["parameters"][1]["name"] == "friction.revolute.coulomb"
    assert mu and float(mu.group(1)) == r["parameters"][1]["estimate"]
    # Estimates of the coefficients the data determine within 4 reported σ of the truth (μ = 0.12,
    # f_v = 0.02 N·s/m for every class in the preset).
    for e in r["parameters"]:
        if e["identifiable"] and e["name"].endswith("coulomb"):
            assert abs(e["estimate"] - 0.12) <= 4 * e["std_correlated"], e


def test_identify_options(setup):
    cfg, robot, t, q, tau = setup
    base = robot.identify(t, q, tau)
    wide = robot.identify(t, q, tau, window=0.3, order=4, reversal_fraction=0.05)
    assert wide["filter"]["order"] == 4 and wide["filter"]["window_samples"] == 301
    assert wide["dropped_edges"] == 300
    assert wide["samples_used"] + wide["dropped_edges"] + wide["dropped_reversal"] == len(t)
    # An explicit guess at the trajectory's start pose: the same assembly mode, the same fit.
    x0 = robot.trajectory()["X"][0]
    same = robot.identify(t, q, tau, guess=x0)
    assert same["parameters"] == base["parameters"]


def cli_error(cli, cfg, tmp_path, t, q, tau, code):
    csv = write_csv(tmp_path / "meas.csv", t, q, tau)
    p = run_cli(cli, cfg, csv, tmp_path / "out")
    assert p.returncode == code, p.stderr
    return csv, p.stderr


def test_bad_data_raises_with_the_cli_message(cli, setup, tmp_path):
    cfg, robot, t, q, tau = setup
    nan = tau.copy()
    nan[9, 1] = np.nan
    unsorted = t.copy()
    unsorted[9] = unsorted[7] + 0.5e-3
    jitter = t.copy()
    jitter[9] += 1e-5
    rest = np.repeat(q[:1], len(t), axis=0)
    cases = [
        # (what, t, q, tau, exit code, class, words of the message)
        ("NaN", t, q, nan, 3, rps3.ConfigError, ["tau_2", "row 10", "not a finite"]),
        ("unsorted", unsorted, q, tau, 3, rps3.ConfigError, ["unsorted"]),
        ("non-uniform", jitter, q, tau, 3, rps3.ConfigError, ["not uniform"]),
        ("too short", t[:200], q[:200], tau[:200], 3, rps3.ConfigError, ["too short"]),
        ("at rest", t, rest, tau, 4, rps3.IdentificationError, ["not exciting", "do not move"]),
    ]
    for what, tt, qq, ff, code, cls, words in cases:
        csv, stderr = cli_error(cli, cfg, tmp_path, tt, qq, ff, code)
        with pytest.raises(cls) as e:
            robot.identify(str(csv))
        assert str(e.value) in stderr, (what, str(e.value), stderr)
        with pytest.raises(cls) as e:
            robot.identify(tt, qq, ff)
        msg = str(e.value)
        assert all(w in msg for w in words), (what, msg)
        assert "t, q, tau arrays" in msg, msg


def test_velocity_never_reversing_and_buried_in_noise(cli, setup, tmp_path):
    cfg, robot, t, q, tau = setup
    # Forces buried in noise (σ = 20 kN): no Coulomb coefficient identifiable, exit 4.
    noisy = tau + 2e4 * np.random.default_rng(11).standard_normal(tau.shape)
    csv, stderr = cli_error(cli, cfg, tmp_path, t, q, noisy, 4)
    with pytest.raises(rps3.IdentificationError, match="not exciting") as e:
        robot.identify(str(csv))
    assert str(e.value) in stderr
    # A motion that never reverses: a quarter period of a slow z sine, every leg extending.
    text = exciting_text().replace(
        EXCITING,
        "[trajectory]\nduration = 2.0\nsamples = 2001\nx = { offset = 0.0 }\n"
        "z = { offset = 0.5, amplitude = 0.02, frequency = 0.1 }\n"
        "theta = { offset = 1.1344640137963142 }\n",
    )
    mono_cfg = tmp_path / "mono.toml"
    mono_cfg.write_text(text)
    mono = rps3.Robot.from_toml(mono_cfg)
    sim = mono.simulate()
    mq = np.column_stack([sim[f"q{n}"] for n in (1, 2, 3)])
    mt = np.column_stack([sim[f"tau_{n}"] for n in (1, 2, 3)])
    csv, stderr = cli_error(cli, mono_cfg, tmp_path, sim["t"], mq, mt, 4)
    with pytest.raises(rps3.IdentificationError, match="never reverses") as e:
        mono.identify(str(csv))
    assert str(e.value) in stderr and "leg 1" in str(e.value)


def test_missing_column_and_file(cli, setup, tmp_path):
    cfg, robot, t, q, tau = setup
    csv = write_csv(tmp_path / "meas.csv", t, q, tau)
    bad = tmp_path / "bad.csv"
    bad.write_text(csv.read_text().replace("tau_2", "force_2", 1))
    p = run_cli(cli, cfg, bad, tmp_path / "out")
    assert p.returncode == 3
    with pytest.raises(rps3.ConfigError, match="missing column `tau_2`") as e:
        robot.identify(bad)
    assert str(e.value) in p.stderr
    with pytest.raises(rps3.ConfigError, match="cannot read"):
        robot.identify(tmp_path / "absent.csv")


def test_wrong_arguments(setup):
    cfg, robot, t, q, tau = setup
    with pytest.raises(TypeError, match="t: expected a float64"):
        robot.identify(t.astype(np.float32), q, tau)
    with pytest.raises(TypeError, match="q: expected a float64"):
        robot.identify(t, q.astype(np.int64), tau)
    with pytest.raises(ValueError, match=r"tau: expected shape \(2001, 3\)"):
        robot.identify(t, q, tau[:-1])
    with pytest.raises(ValueError, match=r"t: expected shape \(N,\)"):
        robot.identify(q, q, tau)
    with pytest.raises(ValueError, match="q, tau: required"):
        robot.identify(t)
    with pytest.raises(ValueError, match="either a measurement CSV path or the arrays"):
        robot.identify("meas.csv", q, tau)
    with pytest.raises(ValueError, match="params"):
        robot.identify(t, q, tau, params="payload")
    with pytest.raises(ValueError, match="guess"):
        robot.identify(t, q, tau, guess=[0.0, 0.5])
