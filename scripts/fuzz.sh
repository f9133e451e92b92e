#!/usr/bin/env bash
# Fuzzes every input format with libFuzzer (clang, ASan + UBSan), and the
# render paths: target "render" (tests/fuzz/fuzz_render.c) reads a volume
# of any format, classifies it and renders it with both renderers; targets
# "mol" and "mesh" (tests/fuzz/fuzz_geom.c) read atoms and meshes and
# scan-convert them; target "ctbl" (tests/fuzz/fuzz_colortable.c) reads
# color tables and classifies a label map with them.
#   scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]    (default 30 s, all)
# Seeds: see seeds_for below, and the regression inputs in
# tests/data/bad/<target>/.  A crash, leak, hang (> 10 s per input) or
# sanitizer report stops that target, keeps the input as
# build-fuzz/<target>/crash-* and makes the script exit 1.  Turn each one
# into a regression input: copy it into tests/data/bad/<target>/ (make test
# reads every file there).
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-30}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(nrrd nifti meta mrc den raw cache png dicom render mol mesh ctbl)
CC=${FUZZ_CC:-clang}
B=build-fuzz
flags="-g -O1 -std=c11 -D_DEFAULT_SOURCE -Iinclude -Isrc -fno-omit-frame-pointer \
  -fsanitize=address,undefined -fno-sanitize-recover=undefined -DVW_NO_THREADS"
mkdir -p "$B/obj"
# objects made with other flags or another compiler are rebuilt
if [ "$(cat "$B/obj/flags" 2>/dev/null)" != "$CC $flags" ]; then
    rm -f "$B"/obj/*.o
    printf '%s\n' "$CC $flags" > "$B/obj/flags"
fi
# the newest header: every source includes the public one and some private
newest=include/voxwarp.h
for h in src/*.h; do [ ! "$h" -nt "$newest" ] || newest=$h; done
# the AVX2 kernels with the Makefile's flags, so that they are fuzzed too
# (the CPU picks them at run time; without -mavx2 the file is a stub)
avx2=""
case "$($CC -dumpmachine)" in x86_64-* | i?86-*) avx2="-mavx2 -ffp-contract=off" ;; esac
objs=()
for s in src/*.c; do
    o="$B/obj/$(basename "${s%.c}").o"
    if [ ! -f "$o" ] || [ "$s" -nt "$o" ] || [ "$newest" -nt "$o" ]; then
        extra=""
        [ "$s" != src/composite_avx2.c ] || extra=$avx2
        $CC $flags $extra -fsanitize=fuzzer-no-link -c "$s" -o "$o"
    fi
    objs+=("$o")
done
libs="$(pkg-config --libs libpng zlib 2>/dev/null || echo -lpng -lz) -lm"

# Seeds: the small valid files of tests/fuzz/seeds/<target>/ (written by
# tests/fuzz/make-seeds.py) and the real samples under 400 kB.
seeds_for() {
    ls tests/fuzz/seeds/"$1"/* 2>/dev/null || true
    case "$1" in
    mrc) find tests/data -maxdepth 1 \( -name '*.map' -o -name '*.ccp4' -o -name '*.mrc' \) -size -400k ;;
    ctbl) ls tests/data/slicer-colors.ctbl tests/data/itksnap-labels.txt ;;
    mol) find tests/data/model \( -name '*.pdb' -o -name '*.cif' \) -size -400k ;;
    # every format read from memory, and the small sample files
    render)
        ls tests/fuzz/seeds/{nrrd,nifti,meta,mrc,den}/* 2>/dev/null || true
        find tests/data -maxdepth 1 -type f \( -name '*.map' -o -name '*.ccp4' -o -name '*.mrc' \
            -o -name '*.den' -o -name '*.nii*' -o -name '*.nrrd' -o -name '*.mha' \) -size -400k ;;
    esac
}

status=0
for t in "${targets[@]}"; do
    d="$B/$t"
    mkdir -p "$d/corpus"
    if [ "$t" = render ]; then
        $CC $flags -fsanitize=fuzzer tests/fuzz/fuzz_render.c "${objs[@]}" $libs -o "$d/fuzz_$t"
    elif [ "$t" = mol ] || [ "$t" = mesh ]; then # the geometry readers + scan conversion
        $CC $flags -fsanitize=fuzzer -DFUZZ_GEOM=$([ "$t" = mol ] && echo 1 || echo 2) \
            tests/fuzz/fuzz_geom.c "${objs[@]}" $libs -o "$d/fuzz_$t"
    elif [ "$t" = ctbl ]; then
        $CC $flags -fsanitize=fuzzer tests/fuzz/fuzz_colortable.c "${objs[@]}" $libs \
            -o "$d/fuzz_$t"
    else
        $CC $flags -fsanitize=fuzzer -DFUZZ_FORMAT="\"$t\"" tests/fuzz/fuzz_read.c "${objs[@]}" \
            $libs -o "$d/fuzz_$t"
    fi
    for f in $(seeds_for "$t"); do cp -n "$f" "$d/corpus/" 2>/dev/null || true; done
    [ ! -d "tests/data/bad/$t" ] || cp -n tests/data/bad/"$t"/* "$d/corpus/" 2>/dev/null || true
    [ -n "$(ls -A "$d/corpus")" ] || printf 'seed' > "$d/corpus/seed"
    echo "fuzz: $t for ${secs}s"
    if ! (cd "$d" && ASAN_OPTIONS=detect_leaks=1 ./"fuzz_$t" -max_total_time="$secs" \
            -max_len=262144 -timeout=10 -rss_limit_mb=1024 -print_final_stats=1 \
            corpus >log.txt 2>&1); then
        echo "fuzz: $t FAILED; see $d/log.txt and $d/crash-* / leak-* / timeout-*"
        tail -n 30 "$d/log.txt"
        status=1
    else
        grep -E '^stat::number_of_executed_units|^stat::peak_rss_mb' "$d/log.txt" | sed "s/^/fuzz: $t /"
    fi
done
exit $status
