# Sourced by tools/rcsim and tools/test: make .venv with rcsim installed, once per change
# of pyproject.toml, and the system libraries headless rendering needs.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"

pick_python() {
  for py in python3.11 python3.12 python3.13 python3; do
    if command -v "$py" >/dev/null 2>&1 &&
       "$py" -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null; then
      echo "$py"; return 0
    fi
  done
  echo "rcsim needs Python >= 3.11" >&2; return 1
}

# MuJoCo renders off-screen through EGL (Mesa on the CPU): install it where it is missing.
if ! ldconfig -p 2>/dev/null | grep -q 'libEGL.so.1'; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    echo "installing EGL/Mesa for headless rendering ..." >&2
    apt-get update -qq && apt-get install -y -qq libegl1 libegl-mesa0 libgl1-mesa-dri libopengl0 >&2
  else
    echo "warning: no libEGL.so.1 found; install Mesa's EGL (e.g. libegl1 libegl-mesa0)" >&2
  fi
fi

stamp="$VENV/.rcsim-installed-$(sha1sum "$ROOT/pyproject.toml" | cut -c1-12)"
if [ ! -f "$stamp" ]; then
  if [ ! -x "$VENV/bin/python" ]; then
    echo "creating $VENV ..." >&2
    "$(pick_python)" -m venv "$VENV"
  fi
  echo "installing rcsim and its dependencies into $VENV ..." >&2
  "$VENV/bin/python" -m pip install -q --upgrade pip >&2
  "$VENV/bin/python" -m pip install -q -e "$ROOT[dev]" >&2
  rm -f "$VENV"/.rcsim-installed-*
  touch "$stamp"
fi
export MUJOCO_GL="${MUJOCO_GL:-egl}"
