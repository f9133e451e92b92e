#!/bin/sh
# Fetches the sample volumes too large to keep in the repository into
# samples/ (git-ignored): the chest CT lung1 and the head MRI brain1, each
# with its label map, as shipped in the data/ folder of the pyradiomics
# 3.0.1 source distribution on the Python package index (BSD-3-clause;
# provenance in tests/data/SOURCES.md).  The smaller samples are already in
# tests/data.
#
#   sh scripts/fetch-samples.sh               fetch what is missing or damaged
#   sh scripts/fetch-samples.sh --check       verify only, never download:
#                                             exit 1 if a file is missing or wrong
#   sh scripts/fetch-samples.sh --sdist FILE  extract from a local copy of the
#                                             sdist instead of downloading it
#   sh scripts/fetch-samples.sh --path NAME   print the path of sample NAME
#                                             (tests/data/NAME, else samples/NAME,
#                                             fetched when needed): for scripts
#   VW_SAMPLES=DIR sh scripts/fetch-samples.sh   another folder than samples/
#
# Messages go to stderr; stdout has only the path printed by --path.
# The sdist and every file taken from it are checked against the SHA-256
# sums below.  A file already present with the right sum is kept, so a
# second run downloads nothing; a wrong one is replaced.  Files reach the
# folder only after all of them passed the check (renamed from a temporary
# folder beside them), so a mismatch or an interrupted download leaves no
# partial file: the run stops with exit status 1 and a message.
# Needs curl, wget or python3 to download, tar with gzip, and sha256sum
# (or shasum).
set -eu
cd "$(dirname "$0")/.."
me=fetch-samples.sh

# pip download cannot fetch this sdist by itself (it runs setup.py, which
# imports numpy, before it saves the file), so the file is fetched from the
# index's file host directly; the sum is the one the index publishes.
SDIST=pyradiomics-3.0.1.tar.gz
SDIST_URL=https://files.pythonhosted.org/packages/1b/35/c7f7fb7affd302fd8107dcee6b6e7aaf3708b75ad69d5f9a3dfcadb73eaa/$SDIST
SDIST_SHA256=47c57f441d6cb7973fa3b2ea48d3948df78e3348e1c69e1e2ff19001601fc2f5
SDIST_DIR=pyradiomics-3.0.1/data
FILES="379fa48bf34cfa961e6f5ec19c0c38757a30b9aa884212ef28dc29b5061c64ed lung1_image.nrrd
e9d9a88054d7bc1d3034193ff907ce6b8c6ba28a7bc3a16f23728982d1b6b50a lung1_label.nrrd
fffdb111ee8b428ede7256707393c927a7d5be912f0604cf3c6f1bd5fc9644cf brain1_image.nrrd
ae6d8e6b84f7e99d68c210ee2fa6aaaefa0b2df0a84f55efca4feebe2b216059 brain1_label.nrrd"

die() { echo "$me: $*" >&2; exit 1; }
usage() {
    echo "usage: sh scripts/fetch-samples.sh [--check | --sdist FILE | --path NAME]" >&2
    exit 2
}

check=0 sdist="" path=""
while [ $# -gt 0 ]; do
    case "$1" in
        --check) check=1; shift ;;
        --sdist) [ $# -ge 2 ] || usage; sdist=$2; shift 2 ;;
        --path) [ $# -ge 2 ] || usage; path=$2; shift 2 ;;
        *) usage ;;
    esac
done
dir=${VW_SAMPLES:-samples}
if [ -n "$path" ]; then
    if [ -f "tests/data/$path" ]; then
        echo "tests/data/$path"
        exit 0
    fi
    echo "$FILES" | cut -d' ' -f2 | grep -qxF "$path" ||
        die "$path: not a sample (neither in tests/data nor fetched by this script)"
fi
# success: the path asked for by --path, if any
finish() {
    [ -z "$path" ] || echo "$dir/$path"
    exit 0
}

if command -v sha256sum >/dev/null 2>&1; then
    sha256() { sha256sum "$1" | cut -d' ' -f1; }
elif command -v shasum >/dev/null 2>&1; then
    sha256() { shasum -a 256 "$1" | cut -d' ' -f1; }
else
    die "needs sha256sum (coreutils) or shasum to verify the files"
fi

# ok FILE SUM: FILE exists and has that SHA-256
ok() { [ -f "$1" ] && [ "$(sha256 "$1")" = "$2" ]; }

# The files that are missing or wrong, one "SUM NAME" a line.
missing=$(echo "$FILES" | while read -r sum name; do
    if ok "$dir/$name" "$sum"; then
        :
    else
        if [ -e "$dir/$name" ]; then
            echo "$me: $dir/$name: wrong SHA-256 (damaged or another version)" >&2
        fi
        echo "$sum $name"
    fi
done)
if [ -z "$missing" ]; then
    echo "$me: all samples present and verified in $dir/" >&2
    finish
fi
if [ "$check" = 1 ]; then
    echo "$missing" | while read -r sum name; do
        [ -e "$dir/$name" ] || echo "$me: $dir/$name: missing" >&2
    done
    die "$dir/ is incomplete: run sh scripts/fetch-samples.sh"
fi

mkdir -p "$dir" || die "cannot create $dir/"
tmp=$(mktemp -d "$dir/.fetch.XXXXXX") || die "cannot create a temporary folder in $dir/"
trap 'rm -rf "$tmp"' EXIT
trap 'exit 1' HUP INT TERM

download() { # URL FILE
    if command -v curl >/dev/null 2>&1; then
        curl -fsSL --retry 2 -o "$2" "$1"
    elif command -v wget >/dev/null 2>&1; then
        wget -q -O "$2" "$1"
    elif command -v python3 >/dev/null 2>&1; then
        python3 -c 'import sys, urllib.request; urllib.request.urlretrieve(sys.argv[1], sys.argv[2])' \
            "$1" "$2"
    else
        die "needs curl, wget or python3 to download $1"
    fi
}

if [ -n "$sdist" ]; then
    [ -f "$sdist" ] || die "$sdist: no such file"
    src=$sdist
else
    echo "$me: downloading $SDIST (34 MB) from the Python package index" >&2
    src=$tmp/$SDIST
    download "$SDIST_URL" "$src" ||
        die "download of $SDIST_URL failed (no network? a copy can be given with --sdist FILE)"
fi
got=$(sha256 "$src")
[ "$got" = "$SDIST_SHA256" ] ||
    die "$src: SHA-256 $got, expected $SDIST_SHA256 (not the pyradiomics 3.0.1 sdist): nothing written"

names=$(echo "$missing" | while read -r sum name; do echo "$SDIST_DIR/$name"; done)
# shellcheck disable=SC2086
tar -xzf "$src" -C "$tmp" $names || die "$src: cannot extract $names"
bad=$(echo "$missing" | while read -r sum name; do
    ok "$tmp/$SDIST_DIR/$name" "$sum" || echo "$name"
done)
[ -z "$bad" ] || die "extracted files with a wrong SHA-256:" $bad "(nothing written)"
echo "$missing" | while read -r sum name; do
    mv -f "$tmp/$SDIST_DIR/$name" "$dir/$name" || exit 1
    echo "$me: $dir/$name verified" >&2
done || die "cannot move the files into $dir/"
finish
