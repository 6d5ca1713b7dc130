#!/bin/sh
# Installs the external programs that the test suite talks to the vision service with:
# netcat (OpenBSD's `nc`, a real TCP consumer of the protocol). python3 is used too and is
# expected to be there already. Idempotent: does nothing when `nc` is already installed.
# Debian 12, run as root.
set -eu
if command -v nc >/dev/null 2>&1; then
    echo "install-test-tools: nc already installed, skipping"
    exit 0
fi
if [ "$(id -u)" -ne 0 ]; then
    echo "install-test-tools: must run as root (apt-get)" >&2
    exit 1
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update
apt-get install -y --no-install-recommends netcat-openbsd
