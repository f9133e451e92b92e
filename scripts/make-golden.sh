#!/bin/sh
# Regenerates the golden images in tests/data/golden/ with the ray caster.
#
# Each golden image NAME.png is made from tests/data/<volume> with the
# voxwarp render arguments in NAME.args (one line); tests/test_cli_render.c
# renders the same arguments and compares the result with
# `voxwarp compare --min-psnr`.  Run this after a deliberate change to the
# pipeline or the ray caster, look at the new image, and commit both.
#
#   sh scripts/make-golden.sh            # uses build/voxwarp (builds it)
set -eu
cd "$(dirname "$0")/.."
make -j2 build/voxwarp >/dev/null
for args in tests/data/golden/*.args; do
    name=$(basename "$args" .args)
    volume=${name%%-*}            # brainsmall-face -> brainsmall
    input=$(ls tests/data/"$volume".* | head -n 1)
    # shellcheck disable=SC2046 # the .args line is split into words on purpose
    build/voxwarp render "$input" $(cat "$args") --threads 1 -o tests/data/golden/"$name".png
    echo "wrote tests/data/golden/$name.png from $input $(cat "$args")"
done
