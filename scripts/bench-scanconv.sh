#!/bin/sh
# Times the scan conversion of geometry into a sampled grid: a 10,000-atom
# ball and stick model (copies of tests/data/model/1orc.pdb) into 256^3,
# and a 20,480-triangle mesh sphere into the same grid; medians of REPS
# runs, wall and CPU (one thread: the scan conversion is serial).  Not a
# test.  Usage: scripts/bench-scanconv.sh [REPS] (from the repository root,
# after make).
set -e
reps=${1:-5}
cc -O2 -Iinclude scripts/bench-scanconv.c build/libvoxwarp.a \
    $(pkg-config --libs libpng zlib 2>/dev/null || echo -lpng -lz) \
    $(pkg-config --libs libdeflate 2>/dev/null) -lm -pthread \
    -o build/bench-scanconv
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'); $(date -u +%Y-%m-%dT%H:%MZ)"
build/bench-scanconv --reps "$reps" --atoms 10000 --size 256 tests/data/model/1orc.pdb
