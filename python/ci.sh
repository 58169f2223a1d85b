#!/usr/bin/env bash
# CI for the Python package (python/): a fresh virtualenv, the README's install command
# (`pip install ./python`: maturin builds the abi3 extension in release mode into target/),
# then the pytest suite (which also builds python/reference and the rps3 binary, release, to
# compare against). Needs python3 with venv and pip, the Rust toolchain, and PyPI for
# maturin, numpy and pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo clippy -p rps3-python -p rps3-reference -- -D warnings
venv=target/ci-python-venv
rm -rf "$venv"
python3 -m venv "$venv"
"$venv/bin/pip" install --quiet --upgrade pip
"$venv/bin/pip" install --quiet maturin pytest numpy
"$venv/bin/pip" install --quiet ./python
cd target   # import the installed package, not the source tree
"../$venv/bin/python" -m pytest -q -p no:cacheprovider ../python/tests
