#!/bin/sh
# Checks that what the repository tells users to run works on a fresh
# clone, offline:
#  - no script, source, document or CI step reads the developers' own
#    sample folder (../shared/data): a user has tests/data and the samples/
#    that scripts/fetch-samples.sh makes;
#  - scripts/fetch-samples.sh refuses damaged files: --check fails on a
#    missing or corrupted sample, and a corrupted sdist is rejected before
#    anything is written;
#  - a bare `make` builds everything (the Makefile's default goal is all).
# Prints "fresh-clone: N checks passed" or the failures; exits 1 on any.
#   sh tests/fresh-clone.sh        (run by make test)
set -u
cd "$(dirname "$0")/.."
fails=0 passed=0
pass() { passed=$((passed + 1)); }
fail() { echo "fresh-clone: FAILED: $*" >&2; fails=$((fails + 1)); }

# --- no path of the developers' machine ------------------------------------
hits=$(grep -rInE '\.\./shared|shared/data' scripts src doc .ci tests/data/SOURCES.md \
    tests/*.c tests/*.h Makefile README.md)
if [ -n "$hits" ]; then
    fail "these lines read ../shared/data, which a fresh clone does not have (use tests/data or samples/):"
    echo "$hits" >&2
else
    pass
fi

# --- fetch-samples.sh refuses what does not match ---------------------------
t=$(mktemp -d)
trap 'rm -rf "$t"' EXIT
fetch() { VW_SAMPLES="$t/s" sh scripts/fetch-samples.sh "$@" >"$t/out" 2>&1; }
# expect_fail WHAT PATTERN: the last run exited 1 and said PATTERN
expect_fail() {
    if [ "$rc" -ne 1 ]; then
        fail "$1: exit status $rc, expected 1"; cat "$t/out" >&2
    elif ! grep -q "$2" "$t/out"; then
        fail "$1: no message matching '$2'"; cat "$t/out" >&2
    else
        pass
    fi
}

mkdir "$t/s"
fetch --check; rc=$?
expect_fail "--check on an empty folder" "lung1_image.nrrd: missing"

printf 'NRRD0004\nnot the chest CT\n' >"$t/s/lung1_image.nrrd"
cp "$t/s/lung1_image.nrrd" "$t/damaged"
fetch --check; rc=$?
expect_fail "--check on a corrupted lung1_image.nrrd" "lung1_image.nrrd: wrong SHA-256"

# a tarball laid out like the sdist, with the wrong bytes in it
mkdir -p "$t/fake/pyradiomics-3.0.1/data"
for f in lung1_image lung1_label brain1_image brain1_label; do
    echo "$f" >"$t/fake/pyradiomics-3.0.1/data/$f.nrrd"
done
tar -czf "$t/pyradiomics-3.0.1.tar.gz" -C "$t/fake" pyradiomics-3.0.1
fetch --sdist "$t/pyradiomics-3.0.1.tar.gz"; rc=$?
expect_fail "a corrupted sdist" "SHA-256 .*expected .*nothing written"
# nothing new in the folder (no partial or temporary file), the damaged
# file left as it was
if [ "$(ls -A "$t/s")" != lung1_image.nrrd ]; then
    fail "after the refused sdist the folder holds: $(ls -A "$t/s" | tr '\n' ' ')"
elif ! cmp -s "$t/s/lung1_image.nrrd" "$t/damaged"; then
    fail "the refused sdist changed lung1_image.nrrd"
else
    pass
fi

fetch --sdist "$t/no-such.tar.gz"; rc=$?
expect_fail "a missing --sdist file" "no-such.tar.gz: no such file"

# --- a bare `make` builds everything (README's first step) ------------------
goal=$(${MAKE:-make} -pq -f Makefile 2>/dev/null | sed -n 's/^\.DEFAULT_GOAL := //p')
if [ "$goal" = all ]; then
    pass
else
    fail "the Makefile's default goal is '$goal', not all: a bare make would not build the tool"
fi

if [ "$fails" -gt 0 ]; then
    echo "fresh-clone: $fails failed, $passed passed" >&2
    exit 1
fi
echo "fresh-clone: $passed checks passed"
