#!/bin/sh
# Installs the software Vulkan driver (Mesa lavapipe) and the EGL/GL fallback that the
# headless renderer needs. Idempotent: does nothing when lavapipe is already installed.
# Debian 12, run as root.
set -eu
if ls /usr/share/vulkan/icd.d/lvp_icd*.json >/dev/null 2>&1; then
    echo "install-vulkan: lavapipe already installed, skipping"
    exit 0
fi
if [ "$(id -u)" -ne 0 ]; then
    echo "install-vulkan: must run as root (apt-get)" >&2
    exit 1
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update
apt-get install -y --no-install-recommends mesa-vulkan-drivers libegl1 libegl-mesa0 libgl1-mesa-dri
