#!/bin/sh
# Installs voxwarp's build and test dependencies on Debian / Ubuntu.
#   scripts/install-deps.sh          build + tests
#   scripts/install-deps.sh --oiio   also OpenImageIO (more image formats)
#   scripts/install-deps.sh --fuzz   also clang + libFuzzer (scripts/fuzz.sh)
#   scripts/install-deps.sh --bench  also VolPack, VTK and Xvfb (scripts/bench.sh)
#   scripts/install-deps.sh --volpack  only VolPack (scripts/bench.sh --smoke, CI)
#   scripts/install-deps.sh --update   fetch the package lists even if fresh
#   scripts/install-deps.sh --update-only   only that (CI's first step)
# Elsewhere: a C11 compiler, make, pkg-config, zlib, libpng and cmocka
# (Fedora: gcc make pkgconf zlib-devel libpng-devel libcmocka-devel;
#  Homebrew: pkg-config libpng cmocka; Alpine: build-base pkgconf zlib-dev
#  libpng-dev cmocka-dev).
set -eu
pkgs="build-essential pkg-config zlib1g-dev libpng-dev libdeflate-dev libcmocka-dev"
update=0
for a in "$@"; do
    case "$a" in
    --update) update=1 ;;
    --update-only) update=1; pkgs= ;;
    --oiio) pkgs="$pkgs libopenimageio-dev" ;;
    --bench) pkgs="$pkgs libvolpack1-dev python3-vtk9 xvfb xauth time" ;;
    --volpack) pkgs="$pkgs libvolpack1-dev" ;;
    --fuzz) pkgs="$pkgs clang libclang-rt-14-dev" ;;
    *) echo "install-deps.sh: unknown option $a" >&2; exit 2 ;;
    esac
done
SUDO=
[ "$(id -u)" -eq 0 ] || SUDO=sudo
# Another apt (unattended-upgrades on a fresh machine, a parallel job) may
# hold a lock: wait for it up to 10 minutes instead of failing at once.
# DPkg::Lock::Timeout covers dpkg's lock, but apt-get update does not wait
# for the package lists' lock, so a failure naming a lock is retried.
apt_get() {
    err=$(mktemp)
    end=$(($(date +%s) + 600))
    while :; do
        if DEBIAN_FRONTEND=noninteractive $SUDO apt-get -o DPkg::Lock::Timeout=600 "$@" 2>"$err"; then
            cat "$err" >&2
            rm -f "$err"
            return 0
        fi
        cat "$err" >&2
        if grep -q -e 'Could not get lock' -e 'Unable to lock' "$err" && [ "$(date +%s)" -lt "$end" ]; then
            echo "install-deps.sh: another apt holds the lock; waiting" >&2
            sleep 5
        else
            rm -f "$err"
            return 1
        fi
    done
}
# A fresh machine has no package lists yet: fetch them unless they are
# less than an hour old (so repeated calls, as in CI, stay quick).
if [ "$update" = 1 ] ||
   [ -z "$(find /var/lib/apt/lists -maxdepth 1 -name '*_Packages*' -mmin -60 2>/dev/null | head -n 1)" ]; then
    apt_get update
fi
# shellcheck disable=SC2086
[ -z "$pkgs" ] || apt_get install -y --no-install-recommends $pkgs
