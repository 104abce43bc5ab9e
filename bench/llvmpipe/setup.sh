#!/usr/bin/env bash
# Sets up the llvmpipe peer benchmark: Mesa's EGL/GL packages (Debian) and a
# private virtual environment (bench/llvmpipe/.venv) with moderngl, numpy, pillow.
# Run once: bash bench/llvmpipe/setup.sh
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
pkgs=(libgl1-mesa-dri libegl-mesa0 libegl1 libgl1 libgles2)
missing=()
for p in "${pkgs[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
    echo "installing ${missing[*]}"
    sudo_cmd=""
    [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
    $sudo_cmd apt-get update
    DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y --no-install-recommends "${missing[@]}"
fi
if [ ! -x "$here/.venv/bin/python" ]; then
    python3 -m venv "$here/.venv"
fi
"$here/.venv/bin/python" -m pip install --quiet --upgrade pip
"$here/.venv/bin/python" -m pip install --quiet moderngl numpy pillow
"$here/.venv/bin/python" - <<'PY'
import moderngl
ctx = moderngl.create_standalone_context(backend="egl", require=330)
print("ok:", ctx.info["GL_RENDERER"], ctx.info["GL_VERSION"])
PY
