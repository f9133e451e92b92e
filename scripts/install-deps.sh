#!/bin/sh
# Installs voxwarp's build and test dependencies on Debian / Ubuntu.
#   scripts/install-deps.sh          build + tests
#   scripts/install-deps.sh --oiio   also OpenImageIO (more image formats)
#   scripts/install-deps.sh --fuzz   also clang + libFuzzer (scripts/fuzz.sh)
#   scripts/install-deps.sh --bench  also VolPack, VTK and Xvfb (scripts/bench.sh)
#   scripts/install-deps.sh --volpack  only VolPack (scripts/bench.sh --smoke, CI)
# Elsewhere: a C11 compiler, make, pkg-config, zlib, libpng and cmocka
# (Fedora: gcc make pkgconf zlib-devel libpng-devel libcmocka-devel;
#  Homebrew: pkg-config libpng cmocka; Alpine: build-base pkgconf zlib-dev
#  libpng-dev cmocka-dev).
set -eu
pkgs="build-essential pkg-config zlib1g-dev libpng-dev libcmocka-dev"
for a in "$@"; do
    case "$a" in
    --oiio) pkgs="$pkgs libopenimageio-dev" ;;
    --bench) pkgs="$pkgs libvolpack1-dev python3-vtk9 xvfb xauth time" ;;
    --volpack) pkgs="$pkgs libvolpack1-dev" ;;
    --fuzz) pkgs="$pkgs clang libclang-rt-14-dev" ;;
    *) echo "install-deps.sh: unknown option $a" >&2; exit 2 ;;
    esac
done
SUDO=
[ "$(id -u)" -eq 0 ] || SUDO=sudo
# A fresh machine has no package lists yet: fetch them unless they are
# less than an hour old (so repeated calls, as in CI, stay quick).
if [ -z "$(find /var/lib/apt/lists -maxdepth 1 -name '*_Packages*' -mmin -60 2>/dev/null | head -n 1)" ]; then
    $SUDO apt-get update
fi
# shellcheck disable=SC2086
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y --no-install-recommends $pkgs
