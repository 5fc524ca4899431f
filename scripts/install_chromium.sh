#!/usr/bin/env bash
# Debian's Chromium for the console's browser tests (headless, driven by playwright-core
# with executablePath). Idempotent: does nothing when /usr/bin/chromium is there. Needs
# root (CI runs as root); a test tool's own browser download is not used.
set -euo pipefail
if [ -x /usr/bin/chromium ]; then
    exit 0
fi
if [ "$(id -u)" -ne 0 ]; then
    echo "install_chromium: /usr/bin/chromium is missing; run as root: apt-get install -y chromium" >&2
    exit 1
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update
apt-get install -y --no-install-recommends chromium fonts-dejavu-core
