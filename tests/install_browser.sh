#!/bin/sh
# The browser of tests/test_report_html.py: Debian's chromium and chromium-driver, installed when missing and
# possible (root, or sudo without a password). Never fails: where it cannot install, the test skips and says why.
if command -v chromium >/dev/null 2>&1 && command -v chromedriver >/dev/null 2>&1; then
    exit 0
fi
if ! command -v apt-get >/dev/null 2>&1; then
    echo "browser test: no apt-get here; install Chromium and its driver yourself to run tests/test_report_html.py"
    exit 0
fi
if [ "$(id -u)" = "0" ]; then SUDO=""; elif sudo -n true 2>/dev/null; then SUDO="sudo -n"; else
    echo "browser test: chromium/chromium-driver missing and no root: sudo apt-get install chromium chromium-driver"
    exit 0
fi
echo "browser test: installing chromium and chromium-driver (apt-get)"
$SUDO apt-get update -qq >/dev/null && $SUDO apt-get install -y -qq chromium chromium-driver >/dev/null \
    || echo "browser test: apt-get could not install chromium chromium-driver; tests/test_report_html.py will skip"
exit 0
