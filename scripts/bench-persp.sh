#!/usr/bin/env bash
# Benchmark of perspective against orthographic rendering (not a test: the
# machine may be shared and noisy).  For brainsmall.den and ch2.nii.gz
# (--preset mri-head) at 256x256 and 512x512, both renderers, it renders a
# turn of FRAMES views (RC_FRAMES for the ray caster) with `rotate --jobs 1
# --threads 1` orthographic and with --perspective FOV (shear-warp also
# orthographic with --slices auto, which adds intermediate slices in
# oblique views; the default, like the perspective path, takes one sample
# per slice),
# the five configurations interleaved in each of RUNS rounds, and prints
# the median per-frame CPU time and the perspective / orthographic ratio.  A frame's
# CPU time is that of a run of the turn twice (2 N frames, --to 720) less
# that of a run of it once, over N (the load, precompute and what each view
# direction builds once drop out), from perf stat's task-clock (or, without
# perf, /usr/bin/time's 10 ms user + system): on a loaded machine the wall
# time of a few-millisecond frame says more about the scheduler than about
# the frame (a frame longer than a time slice waits for the next one).
# With CALLGRIND=1 it also counts the shear-warp frames' instructions
# (valgrind --tool=callgrind, collecting inside vw_renderer_render only:
# load does not disturb them).  With python3-vtk9 (and a display or
# xvfb-run) it adds VTK's vtkFixedPointVolumeRayCastMapper, one thread, over
# the same prepared values and ramps (scripts/bench/vtk_persp.py, values
# dumped by scripts/bench/modes_driver.c): FRAMES views of each projection,
# interleaved view by view, in each round; median CPU time of a Render().
# Usage: scripts/bench-persp.sh [BIN]   (RUNS=3 FRAMES=16 RC_FRAMES=1 FOV=40
#                                         CALLGRIND=1 VTK=1)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-build/voxwarp}
runs=${RUNS:-3}
frames=${FRAMES:-16}
rc_frames=${RC_FRAMES:-1}
fov=${FOV:-40}
callgrind=${CALLGRIND:-1}
[ -x "$bin" ] || { echo "bench-persp.sh: no $bin (run make)" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# the mri-head preset's ramps (src/preset.c), for VTK
vtk_ramp=0.12:0,0.35:1 vtk_gramp=0:0,0.3:1
vtk_run=
if [ "${VTK:-1}" = 1 ] && [ -f build/libvoxwarp.a ] && /usr/bin/python3 -c "import vtk" 2>/dev/null; then
    if [ -n "${DISPLAY:-}" ]; then
        vtk_run=/usr/bin/python3
    elif command -v xvfb-run >/dev/null; then
        vtk_run="xvfb-run -a -s -noreset /usr/bin/python3"
    fi
fi
if [ -n "$vtk_run" ]; then
    libs="$(pkg-config --libs libpng zlib 2>/dev/null || echo -lpng -lz) -lm -ldl -pthread"
    grep -q LIBDEFLATE build/config 2>/dev/null && libs="$libs -ldeflate"
    # shellcheck disable=SC2086
    ${CC:-cc} -std=c11 -O2 -D_DEFAULT_SOURCE -pthread -Iinclude -o "$tmp/modes_driver" \
        scripts/bench/modes_driver.c build/libvoxwarp.a $libs || vtk_run=
fi
[ -n "$vtk_run" ] || echo "bench-persp.sh: no VTK (python3-vtk9, build/libvoxwarp.a, a display or xvfb-run): VTK rows left out" >&2

median() { sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
# CPU seconds of one rotate run of n frames
cpu_s() {
    local vwc=$1 size=$2 r=$3 n=$4; shift 4
    local cmd=("$bin" rotate "$vwc" --frames "$n" --size "$size" --elevation 20 --renderer "$r"
               --jobs 1 --threads 1 --png-level 0 --quiet -o "$tmp/f_%d.png" "$@")
    if command -v perf >/dev/null && perf stat -x, -e task-clock true >/dev/null 2>&1; then
        perf stat -x, -e task-clock -o "$tmp/perf" "${cmd[@]}" >/dev/null
        awk -F, '/task-clock/ { printf "%.6f\n", $1 / 1000 }' "$tmp/perf"
    else
        /usr/bin/time -f '%U %S' -o "$tmp/time" "${cmd[@]}" >/dev/null
        awk '{ printf "%.6f\n", $1 + $2 }' "$tmp/time"
    fi
}
# per-frame CPU seconds: (the turn of n frames twice) - (once), over n, so
# that what a view direction builds once (the load, the precompute, the
# orthographic intermediate slices of each principal axis) drops out
frame_s() {
    local vwc=$1 size=$2 r=$3 n=$4; shift 4
    local a b
    a=$(cpu_s "$vwc" "$size" "$r" $((2 * n)) --to 720 "$@")
    b=$(cpu_s "$vwc" "$size" "$r" "$n" "$@")
    awk -v a="$a" -v b="$b" -v n="$n" 'BEGIN { printf "%.6f\n", (a - b) / n }'
}
# instructions of one shear-warp frame at azimuth 37.5, elevation 20: those
# of a rotate over azimuths 37 and 37.5 less those of one over 37 (the
# first frame builds what a view direction needs once, such as the
# orthographic intermediate slices)
cg_ir() {
    local vwc=$1 size=$2 n=$3; shift 3
    valgrind --tool=callgrind --toggle-collect=vw_renderer_render \
        --callgrind-out-file="$tmp/cg.out" "$bin" rotate "$vwc" --size "$size" --from 37 --to 38 \
        --frames "$n" --elevation 20 --threads 1 --jobs 1 --quiet -o "$tmp/cg_%d.png" "$@" 2>&1 |
        sed -n 's/.*Collected : *\([0-9]*\).*/\1/p'
}
frame_ir() {
    local a b
    local vwc=$1 size=$2; shift 2
    a=$(cg_ir "$vwc" "$size" 2 "$@") b=$(cg_ir "$vwc" "$size" 1 "$@")
    echo $((a - b))
}

echo "voxwarp perspective benchmark: --perspective $fov against orthographic, --preset mri-head"
echo "machine: $(nproc) cores, $(sed -n 's/^model name[^:]*: //p' /proc/cpuinfo | head -n 1)"
echo "date: $(date -u '+%Y-%m-%d %H:%M UTC'), runs: $runs (medians), $frames shear-warp / $rc_frames ray-caster frames per run"
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
printf '%-16s %5s %-13s %14s %14s %7s %11s %11s %7s\n' data size renderer "ortho(cpu ms)" "persp(cpu ms)" ratio \
    "ortho(Mi)" "persp(Mi)" ratio
for data in tests/data/brainsmall.den tests/data/ch2.nii.gz; do
    name=$(basename "$data")
    "$bin" prep "$data" --preset mri-head -o "$tmp/v.vwc" >/dev/null
    if [ -n "$vtk_run" ]; then
        info=$("$tmp/modes_driver" dump "$data" "$tmp/v.raw")
        vdim=$(awk '{ print $2 "," $3 "," $4 }' <<<"$info")
        vsp=$(awk '{ print $6 "," $7 "," $8 }' <<<"$info")
    fi
    for size in 256 512; do
        : >"$tmp/so" ; : >"$tmp/sp" ; : >"$tmp/xo" ; : >"$tmp/ro" ; : >"$tmp/rp" ; : >"$tmp/vtk"
        for run in $(seq 1 "$runs"); do
            frame_s "$tmp/v.vwc" "$size" shearwarp "$frames" >>"$tmp/so"
            frame_s "$tmp/v.vwc" "$size" shearwarp "$frames" --perspective "$fov" >>"$tmp/sp"
            frame_s "$tmp/v.vwc" "$size" shearwarp "$frames" --slices auto >>"$tmp/xo"
            frame_s "$tmp/v.vwc" "$size" raycast "$rc_frames" >>"$tmp/ro"
            frame_s "$tmp/v.vwc" "$size" raycast "$rc_frames" --perspective "$fov" >>"$tmp/rp"
            if [ -n "$vtk_run" ]; then
                $vtk_run scripts/bench/vtk_persp.py --input "$tmp/v.raw" --dim "$vdim" \
                    --spacing "$vsp" --ramp "$vtk_ramp" --gradient-ramp "$vtk_gramp" \
                    --size "$size" --views "$frames" --fov "$fov" --threads 1 >>"$tmp/vtk"
            fi
        done
        awk '$2 == "ortho" { print $5 / 1000 }' "$tmp/vtk" >"$tmp/vo"
        awk '$2 == "persp" { print $5 / 1000 }' "$tmp/vtk" >"$tmp/vp"
        cp "$tmp/sp" "$tmp/xp" # the perspective path has no intermediate slices
        iro=- irx=- irp=-
        if [ "$callgrind" = 1 ] && command -v valgrind >/dev/null; then
            iro=$(frame_ir "$tmp/v.vwc" "$size")
            irx=$(frame_ir "$tmp/v.vwc" "$size" --slices auto)
            irp=$(frame_ir "$tmp/v.vwc" "$size" --perspective "$fov")
        fi
        mi() { awk -v a="$1" 'BEGIN { if (a == "-") print "-"; else printf "%.1f", a / 1e6 }'; }
        mratio() { awk -v a="$1" -v b="$2" 'BEGIN { if (a == "-") print "-"; else printf "%.2f", b / a }'; }
        # shearwarp: against the default orthographic frame (one sample per
        # slice, as the perspective path takes); sw-slices-auto: against
        # one with intermediate slices in oblique views
        rs="shearwarp sw-slices-auto raycast"
        [ -s "$tmp/vo" ] && rs="$rs vtk"
        for r in $rs; do
            f=${r:0:1}
            [ "$r" = sw-slices-auto ] && f=x
            o=$(median <"$tmp/${f}o") p=$(median <"$tmp/${f}p")
            case $r in
            shearwarp) a=$(mi "$iro") b=$(mi "$irp") c=$(mratio "$iro" "$irp") ;;
            sw-slices-auto) a=$(mi "$irx") b=$(mi "$irp") c=$(mratio "$irx" "$irp") ;;
            *) a=- b=- c=- ;;
            esac
            printf '%-16s %5s %-13s %14.2f %14.2f %7.2f %11s %11s %7s\n' "$name" "$size" "$r" \
                "$(awk -v x="$o" 'BEGIN { print x * 1000 }')" \
                "$(awk -v x="$p" 'BEGIN { print x * 1000 }')" \
                "$(awk -v a="$o" -v b="$p" 'BEGIN { print b / a }')" "$a" "$b" "$c"
        done
    done
done
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
