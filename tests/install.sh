#!/bin/sh
# Installs voxwarp into a temporary DESTDIR, builds every examples/*.c
# against the installed voxwarp.pc twice, as a user of the package would,
#   shared:  cc ex.c $(pkg-config --cflags --libs voxwarp)
#   static:  the same with pkg-config --static and libvoxwarp.a
# runs both, checks what the shared library exports (the public vw_ API
# only, under its soname), then uninstalls and checks that nothing is left.
#   sh tests/install.sh [MAKE [PREFIX]]     (make check-install runs it)
# The make variables of the build (OIIO=0, THREADS=0, ...) come through
# MAKEFLAGS when make runs this script.
set -eu
make=${1:-make}
prefix=${2:-/usr/local}
cc=${CC:-cc}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "install.sh: $*" >&2; exit 1; }

# a build that is up to date must stay so (see the end)
uptodate=0
$make -q --no-print-directory PREFIX="$prefix" all && uptodate=1
$make -s DESTDIR="$tmp" PREFIX="$prefix" install >/dev/null
lib=$tmp$prefix/lib
# the installed .pc names $prefix; the sysroot maps it into DESTDIR.  Only
# for these calls: make must keep finding libpng and OpenImageIO, or the
# build's configuration would change (and everything be rebuilt).
pc() {
    PKG_CONFIG_LIBDIR="$lib/pkgconfig" PKG_CONFIG_PATH= PKG_CONFIG_SYSROOT_DIR="$tmp" pkg-config "$@"
}
pc --exists voxwarp || fail "pkg-config does not find the installed voxwarp.pc"

version=$(sed -n 's/.*VW_VERSION_STRING "\(.*\)"/\1/p' include/voxwarp.h)
soname=libvoxwarp.so.${version%%.*}
[ -f "$lib/libvoxwarp.so.$version" ] || fail "no $lib/libvoxwarp.so.$version"
[ "$(readlink "$lib/libvoxwarp.so")" = "$soname" ] || fail "libvoxwarp.so is not a link to $soname"
[ "$(readlink "$lib/$soname")" = "libvoxwarp.so.$version" ] || fail "$soname is not a link to libvoxwarp.so.$version"
readelf -d "$lib/libvoxwarp.so.$version" | grep -q "SONAME.*\[$soname\]" ||
    fail "libvoxwarp.so.$version has no soname $soname"
# exported: the public API, all of it (every vw_ function of the static
# library), and nothing else
nm -D --defined-only "$lib/libvoxwarp.so.$version" | awk 'NF == 3 { print $3 }' |
    sed 's/@.*//' | sort -u > "$tmp/dynsyms"
nm -g --defined-only "$lib/libvoxwarp.a" | awk 'NF == 3 && $3 ~ /^vw_[a-z]/ { print $3 }' |
    sort -u > "$tmp/public"
[ -s "$tmp/public" ] || fail "libvoxwarp.a defines no vw_ function"
if ! cmp -s "$tmp/dynsyms" "$tmp/public"; then
    diff "$tmp/public" "$tmp/dynsyms" >&2 || true
    fail "the shared library exports other symbols than the public vw_ API (> extra, < missing)"
fi

n=0
for src in examples/*.c; do
    ex=$(basename "$src" .c)
    # shared: -lvoxwarp alone must bring its own dependencies
    # shellcheck disable=SC2046
    $cc "$src" $(pc --cflags --libs voxwarp) -o "$tmp/$ex-shared" ||
        fail "$ex does not link against the shared library"
    readelf -d "$tmp/$ex-shared" | grep -q "NEEDED.*\[$soname\]" ||
        fail "$ex-shared does not use $soname"
    LD_LIBRARY_PATH="$lib" "$tmp/$ex-shared" >"$tmp/out-shared" || fail "$ex-shared failed"
    # static: libvoxwarp.a plus Libs.private must be enough
    # shellcheck disable=SC2046
    $cc "$src" $(pc --cflags voxwarp) $(pc --static --libs voxwarp |
        sed 's/-lvoxwarp/-Wl,-Bstatic -lvoxwarp -Wl,-Bdynamic/') -o "$tmp/$ex-static" ||
        fail "$ex does not link against the static library with pkg-config --static"
    ! readelf -d "$tmp/$ex-static" | grep -q 'NEEDED.*libvoxwarp' ||
        fail "$ex-static still needs the shared library"
    "$tmp/$ex-static" >"$tmp/out-static" || fail "$ex-static failed"
    cmp -s "$tmp/out-shared" "$tmp/out-static" || fail "$ex: shared and static builds print different output"
    n=$((n + 1))
done
[ "$n" -gt 0 ] || fail "no examples/*.c"

$make -s DESTDIR="$tmp" PREFIX="$prefix" uninstall >/dev/null
rm -f "$tmp/dynsyms" "$tmp/public" "$tmp/out-shared" "$tmp/out-static" "$tmp"/*-shared "$tmp"/*-static
left=$(find "$tmp" ! -type d)
[ -z "$left" ] || fail "make uninstall left: $left"
# installing and uninstalling changed nothing in the build
[ "$uptodate" = 0 ] || $make -q --no-print-directory PREFIX="$prefix" all ||
    fail "the build is no longer up to date after install and uninstall"
echo "install: $n example(s) built and run against the installed library, shared and static; uninstall clean"
