#!/usr/bin/env bash
# The README's test command: the system packages the tests need, the project with its test
# extra, then pytest (arguments pass through: bash tools/run-tests.sh tests/explore -x).
#
# Idempotent: apt-get runs only for what is missing, and only where it can (apt-get
# present and running as root); elsewhere the tests that need a missing program skip and
# say so. chromium + chromium-driver: the explorer's end-to-end tests (headless, driven by
# Selenium). mosquitto: the MQTT broker the hybrid tests start on loopback ports.
set -euo pipefail
cd "$(dirname "$0")/.."

missing=()
command -v chromium >/dev/null 2>&1 || missing+=(chromium)
command -v chromedriver >/dev/null 2>&1 || missing+=(chromium-driver)
{ command -v mosquitto || [ -x /usr/sbin/mosquitto ]; } >/dev/null 2>&1 || missing+=(mosquitto)
if [ ${#missing[@]} -gt 0 ]; then
    if command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
        echo "run-tests: installing ${missing[*]}" >&2
        export DEBIAN_FRONTEND=noninteractive
        apt-get update -qq >/dev/null
        apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null \
            || echo "run-tests: could not install ${missing[*]}; the tests that need them will skip" >&2
    else
        echo "run-tests: ${missing[*]} missing and cannot be installed here (needs apt-get as root);" \
             "the tests that need them will skip" >&2
    fi
fi

python3 -m pip install --quiet ".[test]"
python3 -m pytest "$@"
