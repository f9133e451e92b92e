#!/usr/bin/env bash
# Cross-builds the minimal profile (no OpenImageIO) for other CPUs with
# Debian's cross compilers and runs the whole test suite under qemu-user.
#
#   scripts/cross-test.sh                 aarch64 armhf s390x
#   scripts/cross-test.sh s390x           one target (aarch64, armhf, s390x)
#   CROSS_INSTALL=0 scripts/cross-test.sh never call apt-get
#   CROSS_THREADS=0 scripts/cross-test.sh the THREADS=0 build instead
#
# s390x is big-endian: it proves the readers' byte-order handling on the
# little-endian test files.  Prints one line per target (with the failing
# programs and, counted, the reasons tests were skipped, under it) and a
# summary "cross: N passed, N failed"; exits 1 if any target failed.
# Build dirs: build-cross-ARCH/ (removed by `make clean`).
#
# How: the target's libraries (libc6, libpng, zlib, cmocka) are fetched
# with `apt-get download` and unpacked into build-cross-ARCH/root, which is
# both the link directory and qemu's -L prefix.  That keeps the host's
# package set untouched (no -dev:ARCH install, which Debian refuses when the
# host's and the port's security versions differ, as for s390x), and it
# avoids the cross toolchain's own libc (libc6-ARCH-cross), whose
# pthread_create hangs under Debian 12's qemu-user.  binfmt is not needed:
# every binary is started as `qemu-ARCH -L root BINARY`.  The first run
# needs Debian's package servers and root (apt-get); later runs reuse the
# unpacked roots.  Not part of .ci/run (several minutes under emulation).
set -uo pipefail
cd "$(dirname "$0")/.."

targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(aarch64 armhf s390x)
install=${CROSS_INSTALL:-1}
threads=${CROSS_THREADS:-1}

# target -> Debian architecture, GNU triplet, qemu binary
info() {
    case "$1" in
    aarch64) echo "arm64 aarch64-linux-gnu qemu-aarch64" ;;
    armhf) echo "armhf arm-linux-gnueabihf qemu-arm" ;;
    s390x) echo "s390x s390x-linux-gnu qemu-s390x" ;;
    *) return 1 ;;
    esac
}

SUDO=
[ "$(id -u)" -eq 0 ] || SUDO=sudo
apt_install() {
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get -o DPkg::Lock::Timeout=600 install -y \
        --no-remove "$@"
}

# The cross compiler, qemu-user and the unpacked target root for one target.
prepare() {
    local arch=$1 triplet=$2 qemu=$3 dir=$4
    if ! command -v "$triplet-gcc" >/dev/null || ! command -v "$qemu" >/dev/null; then
        [ "$install" = 1 ] || { echo "missing $triplet-gcc or $qemu"; return 1; }
        apt_install "crossbuild-essential-$arch" qemu-user >/dev/null || return 1
    fi
    [ -e "$dir/root/.complete" ] && return 0
    [ "$install" = 1 ] || { echo "no $dir/root and CROSS_INSTALL=0"; return 1; }
    if ! dpkg --print-foreign-architectures | grep -qx "$arch"; then
        $SUDO dpkg --add-architecture "$arch" && $SUDO apt-get update >/dev/null || return 1
    fi
    rm -rf "$dir/debs" "$dir/root"
    mkdir -p "$dir/debs" "$dir/root"
    # apt-get download runs as _apt where it can: give it a folder it may write
    chmod 777 "$dir/debs"
    (cd "$dir/debs" && apt-get download libc6:"$arch" libgcc-s1:"$arch" libpng16-16:"$arch" \
        libpng-dev:"$arch" zlib1g:"$arch" zlib1g-dev:"$arch" libcmocka0:"$arch" \
        libcmocka-dev:"$arch" >/dev/null 2>&1) || { echo "apt-get download failed"; return 1; }
    for d in "$dir"/debs/*.deb; do
        dpkg -x "$d" "$dir/root" || return 1
    done
    touch "$dir/root/.complete"
}

# Wrapper scripts so that tests/run.sh and the CLI tests (VW_BIN) start the
# target's binaries through qemu.  The tool's wrapper sits beside
# libvoxwarp.a, where test_embedded looks for the library.
wrap() {
    local qemu=$1 root=$2 bin=$3 out=$4
    printf '#!/bin/sh\nexec %s -L %s %s "$@"\n' "$qemu" "$root" "$bin" >"$out"
    chmod +x "$out"
}

run_target() {
    local t=$1 arch triplet qemu
    read -r arch triplet qemu <<<"$(info "$t")" || { echo "unknown target $t"; return 1; }
    local dir=build-cross-$t
    [ "$threads" = 1 ] || dir=$dir-nothreads
    local root=$PWD/$dir/root lib=$PWD/$dir/root/usr/lib/$triplet
    mkdir -p "$dir"
    prepare "$arch" "$triplet" "$qemu" "$dir" || return 1
    local bins=()
    for c in tests/test_*.c; do
        bins+=("$dir/tests/$(basename "$c" .c)")
    done
    make -j2 BUILD="$dir" OIIO=0 THREADS="$threads" \
        CC="$triplet-gcc -isystem $root/usr/include" AR="$triplet-ar" \
        LDFLAGS="-L$lib -L$root/lib/$triplet -Wl,-rpath-link,$lib:$root/lib/$triplet" \
        "$dir/voxwarp" "$dir/examples/embed" "${bins[@]}" >"$dir/cross.log" 2>&1 || { echo "build failed (see $dir/cross.log)"; return 1; }
    if grep -q 'warning:' "$dir/cross.log"; then
        echo "build has warnings (see $dir/cross.log)"
        return 1
    fi
    mkdir -p "$dir/run"
    local progs=()
    for b in "$dir"/tests/test_*; do
        wrap "$qemu" "$root" "$b" "$dir/run/$(basename "$b")"
        progs+=("$dir/run/$(basename "$b")")
    done
    wrap "$qemu" "$root" "$dir/voxwarp" "$dir/voxwarp-qemu"
    wrap "$qemu" "$root" "$dir/examples/embed" "$dir/run/embed"
    # VW_BIN runs the tool through qemu; VW_BIN_ELF is the tool itself, for
    # the tests that inspect the binary (the host's readelf reads any ELF)
    VW_EMBED=$dir/run/embed VW_BIN=$dir/voxwarp-qemu VW_BIN_ELF=$dir/voxwarp \
        OBJDUMP=$triplet-objdump sh tests/run.sh "${progs[@]}" \
        >>"$dir/cross.log" 2>&1
    local rc=$?
    tail -n 1 "$dir/cross.log"
    grep '^failing programs:' "$dir/cross.log"
    # why the skipped tests were skipped (tests/run.sh lists each one)
    sed -n 's/^skipped: [^ ]* ([^)]*): //p' "$dir/cross.log" | sort | uniq -c |
        sed 's/^ *\([0-9]*\) /    \1 skipped: /'
    return $rc
}

pass=0 fail=0
for t in "${targets[@]}"; do
    printf '%-8s ' "$t"
    start=$(date +%s)
    if out=$(run_target "$t" 2>&1); then
        pass=$((pass + 1))
        result=PASS
    else
        fail=$((fail + 1))
        result=FAIL
    fi
    # the first line is the summary: add the time the target took
    printf '%s  %s (%d s)\n' "$result" "$(printf '%s\n' "$out" | head -n 1)" $(($(date +%s) - start))
    printf '%s\n' "$out" | tail -n +2
done
echo "cross: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
