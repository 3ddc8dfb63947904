#!/bin/sh
# Builds the Python package from source into python/target/venv, installs the
# test dependencies (python/tests/requirements.txt: mujoco, matplotlib) and runs its
# pytest suite. Usage: python/run_tests.sh [pytest arguments]
#
# The CLI cross-checks use the root workspace's target/release/dcarc (or
# target/debug/dcarc) when it exists; DCARC_CLI=/path/to/dcarc picks another.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
venv="$here/target/venv"
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --upgrade "maturin>=1.9.4,<2" numpy pytest
"$venv/bin/python" -m pip install --quiet -r "$here/tests/requirements.txt"
"$venv/bin/python" -m pip install --quiet --force-reinstall --no-deps "$here"
cd "$here/.."
exec "$venv/bin/python" -m pytest "$here/tests" "$@"
