#!/bin/sh
# The Python package (python/, `import twin`) built into its own virtual environment in
# target/pyvenv (never the system Python), with what its tests need: maturin (the build
# backend), pytest, gymnasium, pandas and Pillow (an outside PNG decoder the frames are
# checked with). The extension is built in the main crate's target directory and dev
# profile (`maturin develop --profile dev`), so that it reuses the dependencies
# `cargo test` compiled (physics, rendering, images: optimised) and compiles only twin
# itself and pyo3. TWIN_PYVENV and TWIN_PY_PROFILE (release for timings) override.
# Idempotent: the packages are installed once, the extension rebuilt when it changed.
set -e
venv=${TWIN_PYVENV:-target/pyvenv}
profile=${TWIN_PY_PROFILE:-dev}
if ! command -v python3 >/dev/null 2>&1; then
	echo "install-python-package: python3 is missing: install it (apt-get install python3 python3-venv)" >&2
	exit 1
fi
if [ ! -x "$venv/bin/python" ]; then
	python3 -m venv "$venv"
fi
if ! "$venv/bin/python" -c 'import maturin, pytest, gymnasium, pandas, PIL, numpy' >/dev/null 2>&1; then
	echo "install-python-package: installing maturin, pytest, gymnasium, pandas, pillow and numpy into $venv"
	"$venv/bin/python" -m pip install --quiet --disable-pip-version-check maturin pytest pytest-benchmark gymnasium pandas pillow numpy
fi
# maturin develop installs into the environment VIRTUAL_ENV names.
VIRTUAL_ENV="$(cd "$venv" && pwd)" CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$(pwd)/target}" \
	"$venv/bin/maturin" develop --quiet --manifest-path python/Cargo.toml --profile "$profile"
"$venv/bin/python" -c 'import twin'
