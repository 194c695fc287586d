#!/usr/bin/env bash
# make test-ui: install what the real-browser tests need, then run them.
#   Chromium from Debian's `chromium` package (apt-get, only as root), Playwright from environment-ui.txt.
# When a prerequisite cannot be installed this prints "SKIPPED: <reason>" and exits 0; once both are there,
# any failing test fails the run.
set -uo pipefail
cd "$(dirname "$0")/../.."
PY=${1:-.venv/bin/python}
CHROMIUM=${MTLIB_CHROMIUM:-/usr/bin/chromium}
LOG=build/test-ui-install.log
mkdir -p build
skip() { echo "SKIPPED: make test-ui: $*"; exit 0; }

if [ ! -x "$CHROMIUM" ]; then
    if [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null; then
        skip "no Chromium at $CHROMIUM, and installing Debian's chromium needs root and apt-get (as root: apt-get install chromium)"
    fi
    echo "test-ui: installing Debian's chromium with apt-get (log: $LOG)"
    { apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium; } >"$LOG" 2>&1 \
        || skip "apt-get could not install chromium (see $LOG)"
    [ -x "$CHROMIUM" ] || skip "apt-get installed chromium but there is no $CHROMIUM"
fi
if ! "$PY" -c "import playwright" 2>/dev/null; then
    echo "test-ui: installing playwright from environment-ui.txt (log: $LOG)"
    "$PY" -m pip install --quiet -r environment-ui.txt >>"$LOG" 2>&1 || skip "pip could not install environment-ui.txt (see $LOG)"
fi
# the prerequisites are there: a test that cannot start its browser now fails instead of skipping
MTLIB_UI_REQUIRE=1 exec "$PY" -m pytest -q -rs -p no:cacheprovider tests/ui
