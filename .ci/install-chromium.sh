#!/usr/bin/env bash
# Install Debian's chromium for tests/test_reproduce_browser.py, only when it is missing and
# apt is available (the browser test skips, saying so, when Chromium cannot be installed).
# Called from .ci/run:   bash .ci/install-chromium.sh || true
set -u
if command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1; then
  exit 0
fi
if ! command -v apt-get >/dev/null 2>&1; then
  echo "install-chromium: apt-get not available; the browser test will be skipped" >&2
  exit 0
fi
SUDO=""
if [ "$(id -u)" != "0" ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO="sudo -n"; else
    echo "install-chromium: not root and no sudo; the browser test will be skipped" >&2
    exit 0
  fi
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq && $SUDO apt-get install -y -qq chromium >/dev/null \
  || echo "install-chromium: apt-get install chromium failed; the browser test will be skipped" >&2
exit 0
