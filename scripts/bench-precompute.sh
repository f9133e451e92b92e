#!/bin/sh
# Times the precompute (gradients + shading + classification) and a
# reclassification on ch2 (181x217x181) and a 256^3 phantom; prints
# medians.  Not a test.  Usage: scripts/bench-precompute.sh [REPS]
# (run from the repository root after make).
set -e
reps=${1:-5}
# the library may contain the optional OpenImageIO adaptor (make OIIO=auto)
oiio=
if nm build/libvoxwarp.a 2>/dev/null | grep -q vw__oiio; then
    oiio="$(pkg-config --libs OpenImageIO) -lstdc++"
fi
cc -O2 -Iinclude scripts/bench-precompute.c build/libvoxwarp.a \
    $(pkg-config --libs libpng zlib 2>/dev/null || echo -lpng -lz) $oiio -lm -pthread \
    -o build/bench-precompute
ch2=tests/data/ch2.nii.gz
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'); $(date -u +%Y-%m-%dT%H:%MZ)"
for t in 0 1; do
    build/bench-precompute --reps "$reps" --threads "$t" "$ch2" phantom:ml:256
done
build/bench-precompute --reps "$reps" --rgb --preset ct-skin-bone phantom:ml:256 "$ch2"
