#!/usr/bin/env bash
# Makes a venv with DEP-RL (deprl 0.3.2, which needs Python < 3.12 and pulls torch) and the
# somalab package, then runs python/tests/test_deprl_reference.py: somalab.deprl.DEP against
# DEP-RL's own controller, step for step. Usage: scripts/deprl-venv.sh [VENV_DIR] [PYTHON]
set -euo pipefail
cd "$(dirname "$0")/.."
venv="${1:-target/deprl-venv}"
py="${2:-}"
if [ -z "$py" ]; then
  for c in python3.11 python3.10 python3.9 python3; do
    if command -v "$c" >/dev/null 2>&1 && "$c" -c 'import sys; sys.exit(not (3, 9) <= sys.version_info[:2] < (3, 12))'; then
      py="$c"; break
    fi
  done
fi
if [ -z "$py" ]; then
  echo "deprl 0.3.2 needs a Python from 3.9 to 3.11; none found (pass one as the second argument)" >&2
  exit 2
fi
[ -x "$venv/bin/python" ] || "$py" -m venv "$venv"
"$venv/bin/pip" install -q "deprl==0.3.2" "gym==0.26.2" pytest
"$venv/bin/pip" install -q ./python
"$venv/bin/python" -m pytest -q -s python/tests/test_deprl_reference.py
