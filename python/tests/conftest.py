"""Shared fixtures: the repository root, the Rust reference values, the CLI binary."""

import csv
import io
import pathlib
import subprocess

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def cargo(*args: str) -> str:
    """Run cargo at the repository root (release profile, shared target/) and return stdout."""
    return subprocess.run(
        ["cargo", *args], cwd=ROOT, check=True, capture_output=True, text=True
    ).stdout


@pytest.fixture(scope="session")
def reference():
    """reference(preset, coupling) => dict of arrays printed by python/reference (the real-time
    solver called from Rust along the preset's trajectory)."""
    cache = {}

    def get(preset: str, coupling: str = "coupled"):
        key = (preset, coupling)
        if key not in cache:
            text = cargo("run", "--release", "-q", "-p", "rps3-reference", "--", preset, coupling)
            rows = list(csv.reader(io.StringIO(text)))
            num = lambda cells: np.array(  # noqa: E731
                [[float(c) if c else np.nan for c in r] for r in cells], dtype=np.float64
            )
            body = [r[:-1] for r in rows]
            a = num(body)
            cache[key] = {
                "t": a[:, 0],
                "X": a[:, 1:4].copy(),
                "Xd": a[:, 4:7].copy(),
                "Xdd": a[:, 7:10].copy(),
                "tau_ideal": a[:, 10:13],
                "tau": a[:, 13:16],
                "normals": a[:, 16:25],
                "status": [r[-1] for r in rows],
            }
        return cache[key]

    return get


@pytest.fixture(scope="session")
def cli():
    """cli(*args) => CompletedProcess of the rps3 binary (release build at the root)."""
    cargo("build", "--release", "-q", "--bin", "rps3")
    exe = ROOT / "target" / "release" / "rps3"

    def run(*args: str):
        return subprocess.run([str(exe), *args], cwd=ROOT, capture_output=True, text=True)

    return run
