#!/bin/sh
# Checks that a build folder never mixes objects made with different
# flags: after a build, changing CFLAGS, OPT, THREADS or OIIO (OpenImageIO
# installed or removed) rebuilds the objects, changing PREFIX (compiled in
# with OpenImageIO) the plugin loader, and an unchanged configuration
# rebuilds nothing.  Uses a
# temporary build folder and one object of the library and one of the
# programs, so it takes a few seconds.
#   sh tests/config.sh [MAKE]          (make check-config runs it)
set -eu
make=${1:-make}
# this script sets every variable itself: none inherited from a calling make
unset MAKEFLAGS MAKELEVEL MFLAGS || true
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
b=$tmp/build
objs="$b/obj/core.o $b/obj/oiio_load.o $b/obj/cli/main.o"
fail() { echo "config.sh: $*" >&2; exit 1; }
have_oiio=0
pkg-config --exists OpenImageIO 2>/dev/null && have_oiio=1

# build "what" VAR=VALUE...: make the objects; each must be rebuilt
build() {
    what=$1
    shift
    $make BUILD="$b" "$@" $objs >"$tmp/log" 2>&1 || { cat "$tmp/log" >&2; fail "$what: make failed"; }
    for o in $objs; do
        grep -q -- "-o $o\$" "$tmp/log" || fail "$what: $o was not rebuilt"
    done
    # the same configuration again: nothing to do
    $make -q BUILD="$b" "$@" $objs || fail "$what: a second make with the same flags is not up to date"
}

build "first build" OIIO=0
build "CFLAGS changed" OIIO=0 CFLAGS="-g -DVW_CONFIG_TEST"
build "CFLAGS back" OIIO=0
build "OPT changed" OIIO=0 OPT=-O1
build "THREADS=0" OIIO=0 OPT=-O1 THREADS=0
if [ "$have_oiio" = 1 ]; then
    build "OpenImageIO found" OIIO=1 OPT=-O1 THREADS=0
    # PREFIX is compiled into the plugin loader only: that one is rebuilt
    $make BUILD="$b" OIIO=1 OPT=-O1 THREADS=0 PREFIX=/opt/vw $objs >"$tmp/log" 2>&1 ||
        { cat "$tmp/log" >&2; fail "PREFIX changed: make failed"; }
    grep -q -- "VW_PLUGIN_DIR=.*/opt/vw/lib/voxwarp.* -o $b/obj/oiio_load.o\$" "$tmp/log" ||
        fail "PREFIX changed: oiio_load.o was not rebuilt with the new plugin folder"
    ! grep -q -- "-o $b/obj/core.o\$" "$tmp/log" || fail "PREFIX changed: core.o was rebuilt"
    $make -q BUILD="$b" OIIO=1 OPT=-O1 THREADS=0 PREFIX=/opt/vw $objs ||
        fail "PREFIX changed: a second make is not up to date"
else
    echo "config.sh: OpenImageIO not installed, its cases skipped"
fi
echo "config: objects rebuilt after every change of flags, none without one"
