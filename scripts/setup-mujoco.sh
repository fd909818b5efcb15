#!/usr/bin/env bash
# Puts MuJoCo 3.3.5's library, from PyPI's `mujoco` wheel, where `cargo build --features mujoco`
# links it: target/mujoco/lib (.cargo/config.toml points MUJOCO_DYNAMIC_LINK_DIR there, and the
# binaries find it there at run time). The default build needs none of this.
# Usage: scripts/setup-mujoco.sh [PYTHON]   (a Python whose pip may install into a new venv)
set -euo pipefail
cd "$(dirname "$0")/.."
version=3.3.5
python=${1:-python3}
dir=target/mujoco
if ! command -v "$python" >/dev/null 2>&1; then
  echo "setup-mujoco: no $python; install Python 3 (with venv) or pass one: $0 /path/to/python" >&2
  exit 1
fi
if [ ! -x "$dir/venv/bin/python" ]; then
  "$python" -m venv "$dir/venv" || {
    echo "setup-mujoco: $python cannot make a venv (Debian: apt-get install python3-venv)" >&2
    exit 1
  }
fi
"$dir/venv/bin/python" -m pip install -q "mujoco==$version"
pkg=$("$dir/venv/bin/python" -c 'import mujoco, os; print(os.path.dirname(mujoco.__file__))')
lib="$pkg/libmujoco.so.$version"
if [ ! -f "$lib" ]; then
  echo "setup-mujoco: the wheel has no $lib (only Linux x86-64 and aarch64 wheels are known to)" >&2
  exit 1
fi
mkdir -p "$dir/lib"
ln -sf "$(realpath "$lib")" "$dir/lib/libmujoco.so.$version"
ln -sf "libmujoco.so.$version" "$dir/lib/libmujoco.so"
echo "MuJoCo $version: $PWD/$dir/lib (now: cargo build --release -p somalab --features mujoco)"
