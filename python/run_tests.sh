#!/bin/sh
# Builds the Python package from source into python/target/venv and runs its
# pytest suite (python/tests/, which also runs python/examples/).
# Usage: python/run_tests.sh [pytest arguments]
#
# Installs python/tests/requirements.txt (pinned: maturin, numpy, pytest and what
# the examples import) into the venv, then builds and installs the package with
# the maturin build backend — the same build as the README's `pip install
# ./python`, but without build isolation (maturin comes from the venv, so no
# download per build) and with the cargo profile DCARC_PY_PROFILE (default
# release, as pip's; .ci/run uses ci, release at opt-level 1: the cheapest cold
# build measured, python/Cargo.toml). CARGO_TARGET_DIR is honoured.
#
# The CLI cross-checks use the root workspace's target/release/dcarc (or
# target/debug/dcarc) when it exists; DCARC_CLI=/path/to/dcarc picks another.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
venv="$here/target/venv"
profile="${DCARC_PY_PROFILE:-release}"
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
py="$venv/bin/python"
"$py" -m pip install --disable-pip-version-check --quiet -r "$here/tests/requirements.txt"
# The backend runs `maturin` by name: the venv's, on PATH.
PATH="$venv/bin:$PATH" "$py" -m pip install --disable-pip-version-check --quiet \
    --no-build-isolation --no-deps --force-reinstall \
    --config-settings=build-args="--profile $profile" "$here"
cd "$here/.."
exec "$venv/bin/python" -m pytest "$here/tests" "$@"
