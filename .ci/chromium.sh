#!/usr/bin/env bash
# Make a headless browser available for tests/test_report_browser.py, which renders the
# uplink and V&V report pages. Installs Debian's chromium with apt-get when none is on
# PATH; quiet, and never fails the build: without a browser the test skips and says so.
set -u
for b in chromium chromium-browser google-chrome google-chrome-stable; do
    if command -v "$b" >/dev/null 2>&1; then
        exit 0
    fi
done
if ! command -v apt-get >/dev/null 2>&1; then
    echo "chromium.sh: no apt-get here; the browser test will skip" >&2
    exit 0
fi
SUDO=""
if [ "$(id -u)" != "0" ]; then
    if command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then
        SUDO="sudo -n"
    else
        echo "chromium.sh: not root and no password-less sudo; the browser test will skip" >&2
        exit 0
    fi
fi
export DEBIAN_FRONTEND=noninteractive
if $SUDO apt-get update -qq >/dev/null 2>&1 &&
    $SUDO apt-get install -y -qq chromium >/dev/null 2>&1; then
    echo "chromium.sh: installed $(chromium --version 2>/dev/null)" >&2
else
    echo "chromium.sh: could not install chromium; the browser test will skip" >&2
fi
exit 0
