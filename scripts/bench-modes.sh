#!/usr/bin/env bash
# The projection modes' benchmark: MIP frame time of voxwarp's shear-warp
# projector, voxwarp's projection ray caster and VTK's
# vtkFixedPointVolumeRayCastMapper in MIP blend mode, one thread each, the
# same volumes, views (azimuth 360 k / VIEWS, elevation 20) and image size,
# in one run: the two voxwarp renderers interleaved view by view, VTK after
# them in each repetition; medians over views and repetitions.  Then the
# PSNR of shear-warp against the ray caster per mode, and the 8-bit
# encoding's precision, and antialiasing against a converged reference.
# Prints markdown tables on stdout.
#
#   scripts/bench-modes.sh [REPS]     (default 3; about a minute on 2 cores)
#   scripts/bench.sh --modes [REPS]   the same
#
# Volumes: tests/data/ch2.nii.gz (MRI), tests/data/1C3W_10.mrc (density
# map), and samples/lung1_image.nrrd (CT) when scripts/fetch-samples.sh
# has fetched it.  VTK needs python3-vtk9 and, without a display, xvfb-run.
set -euo pipefail
cd "$(dirname "$0")/.."
REPS=${1:-3}
OUT=build/bench
mkdir -p "$OUT"
make -s -j2 build/libvoxwarp.a >&2
LIBS="$(pkg-config --libs libpng zlib 2>/dev/null || echo -lpng -lz) -lm -ldl -pthread"
if grep -q LIBDEFLATE build/config 2>/dev/null || pkg-config --exists libdeflate 2>/dev/null; then
    LIBS="$LIBS -ldeflate"
fi
${CC:-cc} -std=c11 -O2 -Wall -Wextra -D_DEFAULT_SOURCE -pthread -Iinclude \
    -o "$OUT/modes_driver" scripts/bench/modes_driver.c build/libvoxwarp.a $LIBS

PY=/usr/bin/python3
[ -x "$PY" ] || PY=$(command -v python3)
VTK=""
if "$PY" -c "import vtk" 2>/dev/null; then
    if [ -n "${DISPLAY:-}" ]; then
        VTK="$PY"
    elif command -v xvfb-run >/dev/null; then
        VTK="xvfb-run -a -s -noreset $PY"
    fi
fi
[ -n "$VTK" ] || echo "bench-modes: no VTK (python3-vtk9 and a display or xvfb-run): VTK column empty" >&2

SIZE=256
VIEWS=12
vols=(tests/data/ch2.nii.gz tests/data/1C3W_10.mrc)
[ -f samples/lung1_image.nrrd ] && vols+=(samples/lung1_image.nrrd)
log=$OUT/modes.log
: >"$log"
for v in "${vols[@]}"; do
    name=$(basename "$v")
    raw=$OUT/modes_${name%%.*}.raw
    info=$("$OUT/modes_driver" dump "$v" "$raw")
    dim=$(awk '{ print $2 "," $3 "," $4 }' <<<"$info")
    sp=$(awk '{ print $6 "," $7 "," $8 }' <<<"$info")
    for r in $(seq "$REPS"); do
        echo "bench-modes: $name repetition $r" >&2
        "$OUT/modes_driver" time "$v" $SIZE $VIEWS | sed "s|^|vw $name |" >>"$log"
        if [ -n "$VTK" ]; then
            $VTK scripts/bench/vtk_mip.py --input "$raw" --dim "$dim" --spacing "$sp" \
                --size $SIZE --views $VIEWS --threads 1 | sed "s|^|vtk $name |" >>"$log"
        fi
    done
    echo "dims $name $dim" >>"$log"
    "$OUT/modes_driver" psnr "$v" $SIZE $VIEWS | sed "s|^|q $name |" >>"$log"
    rm -f "$raw"
done
"$OUT/modes_driver" banding tests/data/ch2.nii.gz $SIZE 4 '60%,99.9%' >>"$log"

# Antialiasing: --antialias N (N x N larger, box-filtered down) against a
# converged reference (--antialias 8), 96x96 pictures of minified volumes
# (about 0.3 pixel per voxel), PSNR of the 8-bit images.
make -s -j2 build/voxwarp >&2
aa_cases=("tests/data/ch2.nii.gz --preset mri-head --azimuth 30 --elevation 10"
          "tests/data/1C3W_10.mrc --mode mip --colormap inferno --azimuth 30 --elevation 20"
          "tests/data/ch2.nii.gz --mode average --azimuth 60")
for c in "${aa_cases[@]}"; do
    # shellcheck disable=SC2086
    build/voxwarp render $c --size 96 --antialias 8 -o "$OUT/aa_ref.png"
    line="antialias $(tr ' ' '~' <<<"$c")"
    for n in 1 2 3 4; do
        # shellcheck disable=SC2086
        build/voxwarp render $c --size 96 --antialias $n -o "$OUT/aa_$n.png"
        p=$(build/voxwarp compare "$OUT/aa_$n.png" "$OUT/aa_ref.png" | awk '{ print $4 }')
        line="$line $p"
    done
    echo "$line" >>"$log"
done

"$PY" - "$log" "$REPS" <<'EOF'
import statistics, sys
rows = {}
q = {}
dims = {}
banding = []
for line in open(sys.argv[1]):
    w = line.split()
    if w[0] == "vw" and w[2] == "frame":
        rows.setdefault(w[1], {"sw": [], "rc": [], "vtk": [], "psnr": []})
        r = rows[w[1]]
        r["sw"].append(float(w[4])); r["rc"].append(float(w[5])); r["psnr"].append(float(w[6]))
    elif w[0] == "vw" and w[2] == "encode_ms":
        rows.setdefault(w[1], {"sw": [], "rc": [], "vtk": [], "psnr": []}).setdefault("enc", []).append(float(w[3]))
    elif w[0] == "vtk" and w[2] == "frame":
        rows[w[1]]["vtk"].append(float(w[4]))
    elif w[0] == "q":
        q.setdefault(w[1], []).append("%s %s / %s" % (w[3], w[5], w[7]))
    elif w[0] == "dims":
        dims[w[1]] = w[2].replace(",", "x")
    elif w[0] == "banding":
        banding.append(line.strip())
med = lambda v: statistics.median(v) if v else float("nan")
print("MIP, %s reps x 12 views, 256x256, 1 thread, median ms per frame (ratios in the same run):\n" % sys.argv[2])
print("| volume | voxels | shear-warp MIP | ray-caster MIP | VTK MIP | ray / shear | VTK / shear | encoding ms |")
print("|---|---|---|---|---|---|---|---|")
for n, r in rows.items():
    sw, rc, vt = med(r["sw"]), med(r["rc"]), med(r["vtk"])
    print("| %s | %s | %.1f | %.1f | %s | %.1f | %s | %.0f |" % (
        n, dims.get(n, "?"), sw, rc, "%.1f" % vt if r["vtk"] else "-", rc / sw,
        "%.2f" % (vt / sw) if r["vtk"] else "-", med(r.get("enc", []))))
print("\nShear-warp against the ray caster (value planes, covered pixels, peak 1), worst / median PSNR in dB over 12 views:\n")
print("| volume | MIP | MinIP | average |")
print("|---|---|---|---|")
for n, v in q.items():
    d = {x.split()[0]: x.split(" ", 1)[1] for x in v}
    print("| %s | %s | %s | %s |" % (n, d.get("mip"), d.get("minip"), d.get("average")))
print()
for b in banding:
    print("- " + b)
aa = [l.split() for l in open(sys.argv[1]) if l.startswith("antialias ")]
if aa:
    print("\nAntialiasing (--antialias N, box filter) against --antialias 8, 96x96, PSNR in dB:\n")
    print("| picture | N = 1 | 2 | 3 | 4 |")
    print("|---|---|---|---|---|")
    for w in aa:
        print("| `%s` | %s |" % (w[1].replace("~", " ").replace("tests/data/", ""), " | ".join(w[2:6])))
EOF
