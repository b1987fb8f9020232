#!/usr/bin/env bash
# All tests: bash scripts/test.sh [pytest args...]
# Creates .venv (python3 -m venv) and installs requirements-test.txt + wec_twin on first use.
set -euo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/_venv.sh" requirements-test.txt
set +e
"$VENV/bin/python" -m pytest -q test "$@"
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
  echo "[wec_twin] pytest collected no tests: treating as failure" >&2
  exit 1
fi
exit "$rc"
