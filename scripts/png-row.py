#!/usr/bin/env python3
# png-row.py IN1.png IN2.png ... OUT.png: 8-bit RGB PNGs of one height put
# side by side, 4 black pixels apart, for the README's pictures (python3
# only: no ImageMagick needed).  Gray+alpha and RGBA inputs (straight
# alpha) are composited over a checkerboard, as image editors show alpha.
import struct, sys, zlib

def read(path):
    d = open(path, 'rb').read()
    pos, idat, w = 8, b'', None
    while pos < len(d):
        n, kind = struct.unpack('>I4s', d[pos:pos + 8])
        body = d[pos + 8:pos + 8 + n]
        if kind == b'IHDR':
            w, h, depth, ctype = struct.unpack('>IIBB', body[:10])
            assert depth == 8 and ctype in (2, 4, 6), 'an 8-bit RGB, gray+alpha or RGBA PNG expected'
            bpp = {2: 3, 4: 2, 6: 4}[ctype]
        elif kind == b'IDAT':
            idat += body
        pos += 12 + n
    raw, stride, rows, prev = zlib.decompress(idat), bpp * w, [], bytearray(bpp * w)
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
    if bpp != 3:
        rows = [over_checker(r, y, bpp) for y, r in enumerate(rows)]
    return w, h, rows

def over_checker(line, y, bpp):
    # "over" a checkerboard of 10-pixel light and mid gray squares
    out = bytearray()
    for x in range(len(line) // bpp):
        bg = 200 if (x // 10 + y // 10) % 2 == 0 else 120
        px = line[bpp * x:bpp * x + bpp]
        color, a = (px[:1] * 3 if bpp == 2 else px[:3]), px[-1]
        out += bytes(int(c * a / 255 + (1 - a / 255) * bg + 0.5) for c in color)
    return out

imgs = [read(p) for p in sys.argv[1:-1]]
h = imgs[0][1]
assert all(i[1] == h for i in imgs), 'images of one height expected'
gap = bytes(3 * 4)
raw = b''.join(b'\0' + gap.join(bytes(i[2][y]) for i in imgs) for y in range(h))
width = sum(i[0] for i in imgs) + 4 * (len(imgs) - 1)
def chunk(k, b): return struct.pack('>I', len(b)) + k + b + struct.pack('>I', zlib.crc32(k + b))
png = (b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', width, h, 8, 2, 0, 0, 0))
       + chunk(b'IDAT', zlib.compress(raw, 9)) + chunk(b'IEND', b''))
open(sys.argv[-1], 'wb').write(png)
