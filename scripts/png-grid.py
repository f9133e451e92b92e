#!/usr/bin/env python3
"""png-grid.py COLUMNS OUT.png IN.png...: tiles PNG files of one size and
kind (8-bit gray or RGB, as voxwarp writes them) into a grid, row by row,
with a 2-pixel black border around each; Python's standard library only
(for machines without ImageMagick's montage)."""
import struct
import sys
import zlib


def read_png(path):
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", path + ": not a PNG"
    pos, idat, hdr = 8, b"", None
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            hdr = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    w, h, depth, ctype, _, _, interlace = hdr
    assert depth == 8 and ctype in (0, 2) and not interlace, path + ": not 8-bit gray/RGB"
    bpp = 1 if ctype == 0 else 3
    raw, stride, rows, prev = zlib.decompress(idat), w * bpp, [], bytearray(w * bpp)
    for y in range(h):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b, c = prev[i], prev[i - bpp] if i >= bpp else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(line)
        prev = line
    return w, h, ctype, rows


def chunk(kind, body):
    return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))


def main():
    cols, out, ins = int(sys.argv[1]), sys.argv[2], sys.argv[3:]
    imgs = [read_png(p) for p in ins]
    w, h, ctype = imgs[0][:3]
    assert all(i[:3] == (w, h, ctype) for i in imgs), "the images differ in size or kind"
    bpp, b = (1 if ctype == 0 else 3), 2
    nrows = (len(imgs) + cols - 1) // cols
    W, H = cols * (w + 2 * b), nrows * (h + 2 * b)
    canvas = [bytearray(W * bpp) for _ in range(H)]
    for n, (_, _, _, rows) in enumerate(imgs):
        x0, y0 = (n % cols) * (w + 2 * b) + b, (n // cols) * (h + 2 * b) + b
        for y, line in enumerate(rows):
            canvas[y0 + y][x0 * bpp:(x0 + w) * bpp] = line
    raw = b"".join(b"\0" + bytes(r) for r in canvas)
    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", W, H, 8, ctype, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")
    open(out, "wb").write(png)


if __name__ == "__main__":
    main()
