#!/usr/bin/env bash
# Sets up the pyrender benchmark: Mesa's EGL/GL (Debian packages, as
# bench/llvmpipe/setup.sh), a venv (bench/pyrender/.venv) with pyrender and
# Pillow, and the chiaro wheel built from this checkout.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$here/../.."
bash "$root/bench/llvmpipe/setup.sh" >/dev/null
[ -x "$here/.venv/bin/python" ] || python3 -m venv "$here/.venv"
"$here/.venv/bin/pip" install --quiet pyrender pillow "maturin>=1.9.4,<2"
"$here/.venv/bin/maturin" build --release -m "$root/crates/chiaro-py/Cargo.toml" --out "$root/target/bench-wheels"
"$here/.venv/bin/pip" install --quiet --force-reinstall --no-deps "$root"/target/bench-wheels/chiaro-*.whl
