#!/usr/bin/env bash
# One command on a fresh Debian 12 machine (as root): install everything, run the embedded demo.
# Usage: bash scripts/demo.sh [OUT_DIR]     (default OUT_DIR: ./demo-out)
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/install.sh" ""
out="${1:-$SRMYADE_ROOT/demo-out}"
srmyade demo --out "$out"
