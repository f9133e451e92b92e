#!/bin/sh
# Times the precompute (gradients + shading + classification: the
# two-stage path and vw_classify_volume's streaming pass) and a
# reclassification on ch2 (181x217x181) and a 256^3 phantom; prints
# medians, wall and CPU.  Not a test.  Usage: scripts/bench-precompute.sh [REPS]
# (run from the repository root after make).
set -e
reps=${1:-5}
# libvoxwarp.a is C only: OpenImageIO is the plugin build/voxwarp-oiio.so,
# loaded only if an OpenImageIO format is used (not here)
# the link line of the build (build/config: libdeflate when the library uses it)
libs=$(sed -n 's/.*LDLIBS=\(.*\) OIIO_CFLAGS=.*/\1/p' build/config 2>/dev/null)
[ -n "$libs" ] || libs="$(pkg-config --libs libpng zlib 2>/dev/null || echo -lpng -lz) -lm -pthread"
cc -O2 -Iinclude scripts/bench-precompute.c build/libvoxwarp.a $libs -o build/bench-precompute
ch2=tests/data/ch2.nii.gz
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'); $(date -u +%Y-%m-%dT%H:%MZ)"
for t in 0 1; do
    build/bench-precompute --reps "$reps" --threads "$t" "$ch2" phantom:ml:256
done
build/bench-precompute --reps "$reps" --rgb --preset ct-skin-bone phantom:ml:256 "$ch2"
# a given gradient_max (as the side-by-side benchmark's driver): no gradient pre-pass
build/bench-precompute --reps "$reps" --gradient-max 0.1 "$ch2"
