#!/bin/sh
# Makes doc/img/merge.png, the picture of README's "Merged visualizations":
# left, an isodose-like field (nested shells made with `voxwarp phantom`)
# over the MRI head ch2.nii.gz; right, the ball and stick of
# tests/data/model/1orc.pdb inside the density map computed from it.  From
# repository data only; needs python3 (no ImageMagick: the two renders are
# put side by side by the few lines of Python below).
set -eu
cd "$(dirname "$0")/.."
V=${VOXWARP:-build/voxwarp}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
mkdir -p doc/img
"$V" phantom shells --size 61 -o "$T/dose.nrrd"
"$V" render tests/data/ch2.nii.gz --preset mri-head --overlay "$T/dose.nrrd" \
    --overlay-window 0,1 --overlay-origin 95,-5,105 --overlay-iso 0.3w:0.3:1:yellow \
    --overlay-iso 0.62w:0.6:1:orange --overlay-iso 0.95w:0.95:1:red --azimuth -30 \
    --size 256 -o "$T/a.png"
"$V" render tests/data/model/1orc_map.ccp4 --supersample 2,2,2 --crop 24:48,24:48,24:48 \
    --iso 0.6:0.2:1:cyan --color rgb --atoms tests/data/model/1orc.pdb --atom-radius 0.3 \
    --bond-radius 0.12 --zoom 1.3 --elevation 20 --azimuth 30 --size 256 -o "$T/b.png"
python3 - "$T/a.png" "$T/b.png" doc/img/merge.png <<'PY'
import struct, sys, zlib

def read(path):
    d = open(path, 'rb').read()
    pos, idat, w = 8, b'', None
    while pos < len(d):
        n, kind = struct.unpack('>I4s', d[pos:pos + 8])
        body = d[pos + 8:pos + 8 + n]
        if kind == b'IHDR':
            w, h, depth, ctype = struct.unpack('>IIBB', body[:10])
            assert depth == 8 and ctype == 2, 'an 8-bit RGB PNG expected'
        elif kind == b'IDAT':
            idat += body
        pos += 12 + n
    raw, bpp, stride, rows, prev = zlib.decompress(idat), 3, 3 * w, [], bytearray(3 * w)
    for y in range(h):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b, c = prev[i], prev[i - bpp] if i >= bpp else 0
            if f == 1: line[i] = (line[i] + a) & 255
            elif f == 2: line[i] = (line[i] + b) & 255
            elif f == 3: line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(line)
        prev = line
    return w, h, rows

(wa, ha, ra), (wb, hb, rb) = read(sys.argv[1]), read(sys.argv[2])
assert ha == hb
gap = bytes(3 * 4)
raw = b''.join(b'\0' + bytes(ra[y]) + gap + bytes(rb[y]) for y in range(ha))
def chunk(k, b): return struct.pack('>I', len(b)) + k + b + struct.pack('>I', zlib.crc32(k + b))
png = (b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', wa + wb + 4, ha, 8, 2, 0, 0, 0))
       + chunk(b'IDAT', zlib.compress(raw, 9)) + chunk(b'IEND', b''))
open(sys.argv[3], 'wb').write(png)
PY
echo "make-merge-figure.sh: wrote doc/img/merge.png"
