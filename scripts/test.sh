#!/usr/bin/env bash
# One command on a fresh Debian 12 machine (as root): install everything with the test extras,
# run the test suite (YADE tests included). Extra arguments go to pytest, e.g. -m "not yade".
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/install.sh" test
cd "$SRMYADE_ROOT"
set +e
python -m pytest -q --durations=15 "$@"
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
  echo "srmyade test: pytest collected no tests" >&2
fi
exit "$rc"
