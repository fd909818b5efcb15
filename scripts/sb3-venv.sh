#!/usr/bin/env bash
# Makes a venv with Stable-Baselines3 (which pulls torch) and the somalab package, then runs
# python/tests/test_rl_sb3.py: SAC collecting through somalab.rl's DEP exploration.
# Usage: scripts/sb3-venv.sh [VENV_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
venv="${1:-target/sb3-venv}"
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/pip" install -q "stable-baselines3>=2.3" matplotlib pytest
"$venv/bin/pip" install -q ./python
"$venv/bin/python" -m pytest -q -rs python/tests/test_rl_sb3.py
