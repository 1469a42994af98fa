#!/bin/sh
# Installs what orient needs at run time and for its tests, through apt:
# Mesa's lavapipe Vulkan driver (from bookworm-backports, see README.md for
# why), the Vulkan loader and the Khronos validation layer. Idempotent: a
# second run installs nothing. Run as root on Debian 12 (bookworm).
set -eu

MESA_MIN=25 # major version wanted from bookworm-backports

have() { dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q "install ok installed"; }
mesa_major() { dpkg-query -W -f='${Version}' mesa-vulkan-drivers 2>/dev/null | sed 's/^[0-9]*://; s/\..*//'; }

if have libvulkan1 && have vulkan-validationlayers && have mesa-vulkan-drivers \
    && [ "$(mesa_major)" -ge "$MESA_MIN" ] 2>/dev/null; then
    echo "setup: lavapipe $(dpkg-query -W -f='${Version}' mesa-vulkan-drivers), loader and validation layer already installed"
    exit 0
fi

if [ "$(id -u)" != 0 ]; then
    echo "setup: missing Vulkan packages; run this script as root (it uses apt-get)" >&2
    exit 1
fi

export DEBIAN_FRONTEND=noninteractive

# An apt source for bookworm-backports, derived from the machine's own
# bookworm source (same mirror and keyring), so no host name is hard-coded.
backports_source() {
    if grep -rqs "bookworm-backports" /etc/apt/sources.list /etc/apt/sources.list.d/; then
        return 0
    fi
    deb822=/etc/apt/sources.list.d/debian.sources
    if [ -f "$deb822" ] && grep -q '^Suites:.*bookworm-updates' "$deb822"; then
        # Copy the stanza whose Suites are "bookworm bookworm-updates".
        awk 'BEGIN { RS = ""; ORS = "\n\n" }
             /Suites:[ \t]*bookworm[ \t]+bookworm-updates/ {
                 sub(/Suites:[^\n]*/, "Suites: bookworm-backports"); print; exit }' \
            "$deb822" > /etc/apt/sources.list.d/orient-backports.sources
        [ -s /etc/apt/sources.list.d/orient-backports.sources ] && return 0
        rm -f /etc/apt/sources.list.d/orient-backports.sources
    fi
    if [ -f /etc/apt/sources.list ]; then
        line=$(grep -E '^deb [^ ]+ bookworm( |$)' /etc/apt/sources.list | head -n 1 || true)
        if [ -n "$line" ]; then
            echo "$line" | sed 's/ bookworm / bookworm-backports /; s/ bookworm$/ bookworm-backports/' \
                > /etc/apt/sources.list.d/orient-backports.list
            return 0
        fi
    fi
    return 1
}

if backports_source; then
    apt-get update -qq
    apt-get install -y -qq -t bookworm-backports mesa-vulkan-drivers >/dev/null
else
    echo "setup: no bookworm source to derive bookworm-backports from; using bookworm's Mesa" >&2
    apt-get update -qq
    apt-get install -y -qq mesa-vulkan-drivers >/dev/null
fi
apt-get install -y -qq libvulkan1 vulkan-validationlayers >/dev/null
echo "setup: installed lavapipe $(dpkg-query -W -f='${Version}' mesa-vulkan-drivers), $(dpkg-query -W -f='${Version}' libvulkan1) loader, validation layer"
