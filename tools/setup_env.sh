#!/usr/bin/env bash
# Create or reuse the project's virtualenv (.venv, Python 3.11) with the locked
# dependencies, and install the workspace packages in editable mode.
# Idempotent: a stamp holding the hash of everything that affects the install makes a
# second run take well under a second when nothing changed.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
venv="${MORVARID_VENV:-$top/.venv}"
python="${PYTHON:-}"
if [ -z "$python" ]; then
  for cand in python3.11 python3; do
    if command -v "$cand" >/dev/null 2>&1 && "$cand" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))' 2>/dev/null; then
      python=$cand; break
    fi
  done
fi
if [ -z "$python" ]; then
  echo "setup: Python 3.11 is required (the ROS 2 Jazzy wheels are built for cp311/cp312)" >&2
  exit 1
fi

# Debian's chromium for the console's browser tests (Playwright drives it through
# executable_path; never `playwright install`): installed once, quietly, where apt-get is
if [ ! -x /usr/bin/chromium ] && [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
  echo "setup: installing Debian's chromium (the console's browser tests)"
  alog=$(mktemp)
  if ! { DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium >"$alog" 2>&1 \
      || { apt-get update -q >>"$alog" 2>&1 \
           && DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium >>"$alog" 2>&1; }; }; then
    tail -20 "$alog" >&2
    echo "setup: could not install chromium: the console's browser tests will fail" >&2
  fi
  rm -f "$alog"
fi

packages=$(ls -d src/*/ | sed 's:/$::')
stamp_src=$( { cat requirements.lock; for p in $packages; do cat "$p/setup.py" "$p/setup.cfg" "$p/package.xml"; done; } | sha256sum | cut -d' ' -f1)
stamp="$venv/.morvarid-stamp"
if [ -x "$venv/bin/python" ] && [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$stamp_src" ]; then
  echo "setup: $venv is up to date"
  exit 0
fi

if [ ! -x "$venv/bin/python" ]; then
  echo "setup: creating $venv with $python"
  "$python" -m venv "$venv"
fi
export PIP_DISABLE_PIP_VERSION_CHECK=1
"$venv/bin/python" -m pip install --quiet pip==26.3 setuptools==84.2.1 wheel==0.48.0
echo "setup: installing locked dependencies"
"$venv/bin/python" -m pip install --quiet -r requirements.lock
echo "setup: installing workspace packages (editable)"
args=()
for p in $packages; do args+=(-e "$p"); done
# setuptools warns at length about every editable install: keep that in a log, show it
# only if the install fails
log="$venv/morvarid-editable-install.log"
if ! "$venv/bin/python" -m pip install --quiet --no-deps --no-build-isolation "${args[@]}" >"$log" 2>&1; then
  cat "$log" >&2
  echo "setup: installing the workspace packages failed (log: $log)" >&2
  exit 1
fi
echo "$stamp_src" > "$stamp"
echo "setup: done ($venv)"
