#!/usr/bin/env bash
# Side-by-side benchmark: voxwarp against VolPack (the original shear-warp
# library) and VTK's CPU ray caster, on the same volumes, transfer
# functions, thresholds, image sizes and views.
#
#   scripts/bench.sh            full run (about 10 minutes on 2 cores), writes
#                               bench/results.md: the per-frame sweep, then
#                               the --rotate rows
#   scripts/bench.sh --rotate   only the end-to-end job: `voxwarp rotate` of
#                               ch2 (--preset mri-head), 360 frames at
#                               512x512 to PNG files and as a raw stream to
#                               /dev/null, wall and CPU time with and
#                               without the precompute (--json phases);
#                               about a minute
#   scripts/bench.sh --scale    growth with the volume and image size:
#                               Marschner-Lobb 128^3..512^3 at 256^2..2048^2,
#                               voxwarp (1 and 2 threads) and VolPack: frame
#                               time, precompute, encoding bytes, peak
#                               memory; a table in bench/results.md and the
#                               plot bench/scale.svg (an SVG that run.py
#                               writes itself: no plotting package); a few
#                               minutes on 2 cores, the volumes (up to
#                               128 MB each) written once to build/bench/data
#   scripts/bench.sh --lighting the per-view (camera) lighting mode against the
#                               baked one on the sweep's volumes: frame time
#                               gray and RGB, 1 and 2 threads (the two modes
#                               of a row one after the other), precompute,
#                               encoding bytes per voxel, the shading table's
#                               build per frame, and VolPack re-shading every
#                               frame (vpShadeTable + render, the camera
#                               mode's peer) right after each row's two
#                               modes: camera / VolPack per row; a few minutes
#   scripts/bench.sh --perspective  the perspective shear-warp frame against
#                               the orthographic one on the sweep's volumes,
#                               views and thresholds, gray and RGB, one
#                               thread, the two projections' frames
#                               interleaved in one process (--fov DEG, 40);
#                               a few minutes
#   scripts/bench.sh --modes [REPS]  MIP: voxwarp shear-warp, voxwarp ray
#                               caster and VTK's MIP in one run, PSNR per
#                               mode, the encoding's precision
#                               (scripts/bench-modes.sh); about a minute
#   scripts/bench.sh --smoke    one tiny configuration of each program, a few
#                               seconds (run by .ci/run)
#   make bench                  the same as scripts/bench.sh
#
# Each mode rewrites only its own sections of bench/results.md and keeps
# the others and everything from "# Other measurements" on.  Options after
# the mode are passed to scripts/bench/run.py:
#   --reps N (3)  --volumes brainsmall,ch2,lung1,ml256  --fov DEG (--perspective)
#   --no-vtk  --out FILE
#
# The volumes are tests/data's, except lung1: samples/lung1_image.nrrd,
# which the full run fetches with scripts/fetch-samples.sh when it is
# missing (offline: --volumes brainsmall,ch2,ml256).  --smoke needs only
# tests/data.
#
# Needs libvolpack1-dev (installed here when missing and running as root),
# a C compiler and libpng; the full run also python3; the VTK part needs
# python3-vtk9 and, without a display, xvfb-run (all: install-deps.sh --bench).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
OUT=build/bench
mkdir -p "$OUT"

mode=full
if [ "${1:-}" = --modes ]; then
    # the projection modes (MIP against the ray caster and VTK): their own script
    shift
    exec scripts/bench-modes.sh "$@"
fi
case "${1:-}" in
--smoke | --rotate | --scale | --lighting | --perspective)
    mode=${1#--}
    shift
    ;;
esac

say() { echo "bench: $*" >&2; }

# --- VolPack ---------------------------------------------------------------
if [ ! -f /usr/include/volpack.h ]; then
    if [ "$(id -u)" -eq 0 ] && command -v apt-get >/dev/null; then
        say "installing libvolpack1-dev"
        DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends libvolpack1-dev >&2
    else
        say "VolPack is missing: run scripts/install-deps.sh --bench (or apt-get install libvolpack1-dev)"
        exit 1
    fi
fi

# --- build the drivers -------------------------------------------------------
CC=${CC:-cc}
CFLAGS_BENCH="-std=c11 -O2 -Wall -Wextra -D_DEFAULT_SOURCE"
PNGLIBS=$(pkg-config --libs libpng 2>/dev/null || echo -lpng)
$CC $CFLAGS_BENCH -o "$OUT/volpack_driver" scripts/bench/volpack_driver.c \
    scripts/bench/bench_common.c -lvolpack $PNGLIBS -lm
if [ "$mode" = smoke ]; then
    make -s -j2 build/libvoxwarp.a >&2
else
    make -s -j2 build/libvoxwarp.a build/voxwarp >&2
fi
VW_LIBS="$(pkg-config --libs libpng zlib 2>/dev/null || echo -lpng -lz) -lm -pthread"
$CC $CFLAGS_BENCH -pthread -Iinclude -Isrc -o "$OUT/voxwarp_driver" scripts/bench/voxwarp_driver.c \
    scripts/bench/bench_common.c build/libvoxwarp.a $VW_LIBS

# --- VTK available? ----------------------------------------------------------
PY=/usr/bin/python3
[ -x "$PY" ] || PY=$(command -v python3 || true)
VTK_RUN=""
if [ -n "$PY" ] && "$PY" -c "import vtk" 2>/dev/null; then
    if [ -n "${DISPLAY:-}" ]; then
        VTK_RUN="$PY"
    elif command -v xvfb-run >/dev/null; then
        VTK_RUN="xvfb-run -a -s -noreset $PY"
    else
        say "VTK found but no display and no xvfb-run: VTK part skipped (apt-get install xvfb)"
    fi
else
    say "python3-vtk9 is not installed: VTK part skipped (scripts/install-deps.sh --bench)"
fi

if [ "$mode" = smoke ]; then
    # brainsmall.den as shipped with VolPack: 62-byte header, then 8-bit voxels.
    args=(--input tests/data/brainsmall.den --offset 62 --dim 128,128,84
          --ramp 0:0,24:1 --gradient-ramp 0:0,5:0,20:1 --sizes 128 --views 4
          --color rgb --material 1,0.85,0.7 --up 0)
    summary() { # $1 program name; its report on stdin
        local rep pre n med
        rep=$(cat)
        pre=$(awk '/^precompute_ms/ { print $2 }' <<<"$rep")
        n=$(grep -c '^frame' <<<"$rep" || true)
        if [ "$n" -eq 0 ]; then
            say "$1: no frames rendered"
            exit 1
        fi
        med=$(awk '/^frame/ { print $5 }' <<<"$rep" | sort -g | awk '{ t[NR] = $1 } END { print t[int((NR + 1) / 2)] }')
        printf 'smoke: %-8s brainsmall 128x128 rgb: precompute %s ms, median %s ms/frame over %d renders\n' \
            "$1" "${pre:-?}" "$med" "$n"
    }
    "$OUT/volpack_driver" "${args[@]}" | summary volpack
    "$OUT/voxwarp_driver" "${args[@]}" --threads 1,2 | summary voxwarp
    if [ -n "$VTK_RUN" ]; then
        $VTK_RUN scripts/bench/vtk_bench.py "${args[@]}" --threads 2 | summary vtk
    fi
    exit 0
fi

if [ -z "$PY" ]; then
    say "the full run needs python3 (scripts/install-deps.sh --bench)"
    exit 1
fi
exec "$PY" scripts/bench/run.py --root "$ROOT" --bin "$OUT" --voxwarp build/voxwarp \
    --mode "$mode" --vtk-run "$VTK_RUN" "$@"
