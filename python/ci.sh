#!/usr/bin/env bash
# CI for the Python package (python/): a fresh virtualenv under target/, the README's install
# command (`pip install ./python`: pip fetches maturin into its isolated build environment and
# maturin builds the abi3 extension in release mode into the shared target/), then the pytest
# suite (which also builds python/reference and the rps3 binary, release, to compare against;
# .ci/run calls this after its own release build, so the binary is already there). Needs python3
# with venv and pip, the Rust toolchain, and PyPI for maturin, numpy and pytest.
# Measured on the 2-core machine under the load of other builds: 33 min from a cold target/
# (the release builds and a 100 s memory test, since shortened); see .ci/run for the warm figure.
set -euo pipefail
cd "$(dirname "$0")/.."
t0=$SECONDS
cargo clippy -q -p rps3-python -p rps3-reference -- -D warnings
venv=target/ci-python-venv
rm -rf "$venv"
python3 -m venv "$venv"
"$venv/bin/pip" install --quiet --disable-pip-version-check pytest numpy
"$venv/bin/pip" install --quiet --disable-pip-version-check ./python
echo "python/ci.sh: clippy, venv and pip install ./python: $((SECONDS - t0)) s"
cd target   # import the installed package, not the source tree
"../$venv/bin/python" -m pytest -q -p no:cacheprovider --durations=8 ../python/tests
echo "python/ci.sh: total $((SECONDS - t0)) s"
