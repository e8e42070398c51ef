#!/usr/bin/env bash
# Test-only: makes build/lanelet2_venv, a Python virtual environment with Lanelet2 itself (PyPI wheel lanelet2 1.2.3)
# and Shapely, the references test/lanelet2/compare_with_lanelet2.py checks the lane graph against. Never needed at
# run time. Prints the venv's python on success.
# Exit 0: ready; 77: PyPI cannot be reached (callers skip with that message); 1: any other failure.
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${LANELET2_VENV:-$ROOT/build/lanelet2_venv}"
PY="$VENV/bin/python"
check='import lanelet2, shapely, importlib.metadata as m; assert m.version("lanelet2") == "1.2.3", m.version("lanelet2")'
if [ -x "$PY" ] && "$PY" -c "$check" 2>/dev/null; then
  echo "$PY"
  exit 0
fi
# Debian's python3 (python3-venv, scripts/install_deps.sh) first; the wheel needs CPython 3.8-3.12.
base=""
for cand in /usr/bin/python3 python3; do
  if command -v "$cand" >/dev/null && "$cand" -c 'import venv, ensurepip' 2>/dev/null; then
    base="$cand"
    break
  fi
done
if [ -z "$base" ]; then
  echo "lanelet2_venv: no python3 with the venv module (apt-get install python3-venv)" >&2
  exit 1
fi
mkdir -p "$(dirname "$VENV")"
(flock 9
  if ! { [ -x "$PY" ] && "$PY" -c "$check" 2>/dev/null; }; then
    rm -rf "$VENV"
    "$base" -m venv "$VENV" >&2 || exit 1
    if ! "$PY" -m pip install --disable-pip-version-check -q "lanelet2==1.2.3" "shapely>=2,<3" >&2; then
      if ! "$PY" -c 'import urllib.request; urllib.request.urlopen("https://pypi.org/simple/lanelet2/", timeout=15)' \
          2>/dev/null; then
        echo "lanelet2_venv: PyPI (https://pypi.org) cannot be reached; Lanelet2 cannot be installed" >&2
        rm -rf "$VENV"
        exit 77
      fi
      echo "lanelet2_venv: pip install lanelet2==1.2.3 shapely failed" >&2
      rm -rf "$VENV"
      exit 1
    fi
  fi
) 9>"$(dirname "$VENV")/.lanelet2_venv.lock"
rc=$?
[ $rc -ne 0 ] && exit $rc
"$PY" -c "$check" >&2 || exit 1
echo "$PY"
