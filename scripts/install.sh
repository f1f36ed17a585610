#!/usr/bin/env bash
# Install what srmyade needs on Debian 12 (as root): apt yade + python3-venv, then the package
# in a virtual environment at $SRMYADE_VENV (default ./.venv). Sourced by demo.sh and test.sh.
# Usage: source scripts/install.sh [EXTRAS]   e.g. EXTRAS=test
set -euo pipefail
SRMYADE_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
SRMYADE_VENV="${SRMYADE_VENV:-$SRMYADE_ROOT/.venv}"
extras="${1:-}"

apt_pkgs=()
command -v yade >/dev/null 2>&1 || apt_pkgs+=(yade)
python3 -c "import ensurepip, venv" >/dev/null 2>&1 || apt_pkgs+=(python3-venv python3-pip)
# one DST over several processes (`srmyade run dst --mpi N`): Debian's mpi4py + OpenMPI for YADE's Python
command -v mpiexec >/dev/null 2>&1 || apt_pkgs+=(openmpi-bin)
/usr/bin/python3 -c "import mpi4py" >/dev/null 2>&1 || apt_pkgs+=(python3-mpi4py)
# the test extras also render report.html in headless Chromium (the screenshot test)
if [ "$extras" = "test" ]; then command -v chromium >/dev/null 2>&1 || apt_pkgs+=(chromium); fi
if [ "${#apt_pkgs[@]}" -gt 0 ]; then
  if [ "$(id -u)" -ne 0 ]; then
    echo "srmyade install: need root to apt-get install ${apt_pkgs[*]} (or install them yourself)" >&2
    exit 1
  fi
  echo "srmyade install: apt-get install ${apt_pkgs[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${apt_pkgs[@]}" >/dev/null
fi

if [ ! -x "$SRMYADE_VENV/bin/python" ]; then
  echo "srmyade install: creating virtual environment $SRMYADE_VENV"
  python3 -m venv "$SRMYADE_VENV"
fi
spec="$SRMYADE_ROOT"
[ -n "$extras" ] && spec="$SRMYADE_ROOT[$extras]"
echo "srmyade install: pip install -e $spec"
"$SRMYADE_VENV/bin/python" -m pip install -q --disable-pip-version-check --upgrade pip >/dev/null
"$SRMYADE_VENV/bin/python" -m pip install -q --disable-pip-version-check -e "$spec"
export PATH="$SRMYADE_VENV/bin:$PATH"
echo "srmyade install: $(srmyade --version), yade $(command -v yade)"
