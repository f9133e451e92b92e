#!/usr/bin/env python3
"""mkvol.py - writes the benchmark's input volumes once, as raw 8-bit files
(x fastest) that every program reads, so that the inputs are identical:

  brainsmall  VolPack's brainsmall.den (128x128x84, already 8-bit)
  ch2         Colin27 T1 MRI ch2.nii.gz (181x217x181, already 8-bit)
  lung1       chest CT lung1_image.nrrd (512x512x48 int16 Hounsfield units,
              0.57x0.57x5 mm), windowed -1000..1000 HU -> 0..255
  ml256       Marschner-Lobb signal (f_M = 6, alpha = 0.25 on [-1, 1]^3),
              256^3 samples, [0, 1] -> 0..255; mlN: N^3 samples of it (the
              scale run's family, N = 8..1024)

  mkvol.py OUTDIR NAME...   prints "NAME FILE X,Y,Z SX,SY,SZ" per volume;
                            an existing file is reused.
The sample files are tests/data's, or samples/'s (lung1, fetched by
scripts/fetch-samples.sh when missing).  Standard library only (no numpy)."""

import gzip
import math
import os
import struct
import subprocess
import sys

CT_WINDOW = (-1000.0, 1000.0)
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def sample(name):
    """Path of sample file NAME, as scripts/fetch-samples.sh --path finds
    (or fetches) it."""
    p = subprocess.run(["sh", "scripts/fetch-samples.sh", "--path", name], cwd=ROOT,
                       stdout=subprocess.PIPE, text=True)
    if p.returncode != 0:
        raise SystemExit("mkvol.py: %s is not available (see above); the other volumes "
                         "can be run with --volumes" % name)
    return os.path.join(ROOT, p.stdout.strip())


def den(path):
    raw = open(path, "rb").read()
    return raw[62:62 + 128 * 128 * 84], (128, 128, 84), (1.0, 1.0, 1.0)


def nifti(path):
    raw = gzip.open(path).read()
    end = "<" if struct.unpack("<i", raw[0:4])[0] == 348 else ">"
    dim = struct.unpack(end + "8h", raw[40:56])
    datatype = struct.unpack(end + "h", raw[70:72])[0]
    pixdim = struct.unpack(end + "8f", raw[76:108])
    offset = int(struct.unpack(end + "f", raw[108:112])[0])
    if datatype != 2:  # uint8
        raise SystemExit("mkvol.py: %s: expected uint8 NIfTI data" % path)
    n = dim[1] * dim[2] * dim[3]
    return raw[offset:offset + n], tuple(dim[1:4]), tuple(float(p) for p in pixdim[1:4])


def nrrd_window(path, lo, hi):
    raw = open(path, "rb").read()
    head, _, body = raw.partition(b"\n\n")
    fields = {}
    for line in head.decode("ascii").splitlines()[1:]:
        if line.startswith("#") or ":" not in line:
            continue
        key, _, val = line.partition(":")
        fields[key.strip()] = val.lstrip("=").strip()
    if fields.get("type") not in ("short", "int16", "signed short", "int16_t"):
        raise SystemExit("mkvol.py: %s: expected int16 NRRD data" % path)
    sizes = tuple(int(s) for s in fields["sizes"].split())
    spacing = []
    for vec in fields["space directions"].split():
        comps = [float(c) for c in vec.strip("()").split(",")]
        spacing.append(math.sqrt(sum(c * c for c in comps)))
    if fields.get("encoding") in ("gzip", "gz"):
        body = gzip.decompress(body)
    n = sizes[0] * sizes[1] * sizes[2]
    end = ">" if fields.get("endian") == "big" else "<"
    values = struct.unpack("%s%dh" % (end, n), body[:2 * n])
    # One table over the int16 range: 8-bit = round((v - lo) * 255 / (hi - lo)).
    table = bytes(max(0, min(255, int(math.floor((v - lo) * 255.0 / (hi - lo) + 0.5))))
                  for v in range(-32768, 32768))
    return bytes(table[v + 32768] for v in values), sizes, tuple(spacing)


def marschner_lobb(n, fm=6.0, alpha=0.25):
    """rho = (1 - sin(pi z / 2) + alpha (1 + cos(2 pi fm cos(pi r / 2)))) /
    (2 (1 + alpha)), r = sqrt(x^2 + y^2), sampled at x_i = -1 + 2 i / (n-1)."""
    coord = [-1.0 + 2.0 * i / (n - 1) for i in range(n)]
    norm = 255.0 / (2.0 * (1.0 + alpha))
    plane = [norm * alpha * (1.0 + math.cos(2 * math.pi * fm * math.cos(math.pi *
             math.sqrt(x * x + y * y) / 2))) for y in coord for x in coord]
    out = bytearray()
    for z in coord:
        a = norm * (1.0 - math.sin(math.pi * z / 2)) + 0.5
        out += bytes(int(a + b) for b in plane)
    return bytes(out), (n, n, n), (1.0, 1.0, 1.0)


def make(name):
    if name == "brainsmall":
        return den(sample("brainsmall.den"))
    if name == "ch2":
        return nifti(sample("ch2.nii.gz"))
    if name == "lung1":
        return nrrd_window(sample("lung1_image.nrrd"), *CT_WINDOW)
    if name.startswith("ml") and name[2:].isdigit() and 8 <= int(name[2:]) <= 1024:
        return marschner_lobb(int(name[2:]))
    raise SystemExit("mkvol.py: unknown volume %s" % name)


def main():
    if len(sys.argv) < 3:
        raise SystemExit(__doc__)
    outdir = sys.argv[1]
    os.makedirs(outdir, exist_ok=True)
    for name in sys.argv[2:]:
        path = os.path.join(outdir, name + ".u8")
        meta = path + ".txt"
        if not (os.path.exists(path) and os.path.exists(meta)):
            data, dim, spacing = make(name)
            if len(data) != dim[0] * dim[1] * dim[2]:
                raise SystemExit("mkvol.py: %s: %d bytes for %s" % (name, len(data), dim))
            with open(path + ".tmp", "wb") as f:
                f.write(data)
            os.replace(path + ".tmp", path)
            with open(meta, "w") as f:
                f.write("%s %s %s\n" % (name, ",".join(map(str, dim)),
                                         ",".join("%.6g" % s for s in spacing)))
        name_, dim, spacing = open(meta).read().split()
        print(name_, path, dim, spacing)


if __name__ == "__main__":
    main()
