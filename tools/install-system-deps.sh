#!/usr/bin/env bash
# Debian packages the test suite needs beyond the venv: chromium (the console's and the
# portal's browser tests, with fonts for the page's text) and postgresql (the store tests
# start a throwaway server from its binaries), iproute2 for the two-host test and
# openssl for the console's HTTPS test.
# Idempotent: installs only what is missing; run as root (CI) or with sudo available.
set -euo pipefail

missing=()
command -v chromium >/dev/null 2>&1 || [ -x /usr/bin/chromium ] || missing+=(chromium)
[ -d /usr/share/fonts/truetype/dejavu ] || missing+=(fonts-dejavu-core)
compgen -G '/usr/lib/postgresql/*/bin/initdb' >/dev/null || missing+=(postgresql)
command -v runuser >/dev/null 2>&1 || missing+=(util-linux)
# the console's HTTPS mode makes its self-signed certificate with the openssl command
command -v openssl >/dev/null 2>&1 || missing+=(openssl)
# the two-host test: network namespaces and a veth pair
command -v ip >/dev/null 2>&1 || [ -x /usr/sbin/ip ] || missing+=(iproute2)

if [ ${#missing[@]} -eq 0 ]; then
    echo "system-deps: nothing missing"
    exit 0
fi
echo "system-deps: installing ${missing[*]}"
run=()
if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null 2>&1; then
        run=(sudo)
    else
        echo "system-deps: need root (or sudo) to install ${missing[*]}" >&2
        exit 1
    fi
fi
export DEBIAN_FRONTEND=noninteractive
"${run[@]}" apt-get -o DPkg::Lock::Timeout=600 update
"${run[@]}" apt-get -o DPkg::Lock::Timeout=600 install -y --no-install-recommends "${missing[@]}"
