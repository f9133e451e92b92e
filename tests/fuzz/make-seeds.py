#!/usr/bin/env python3
"""Writes the small, valid seed files the fuzzers start from (one folder per
reader under tests/fuzz/seeds/).  Each exercises a different path of its
reader: encodings, byte orders, scaling, permuted axes.  Needs numpy."""
import gzip
import os
import struct
import zlib

import numpy as np

os.chdir(os.path.join(os.path.dirname(os.path.abspath(__file__)), "seeds"))
for d in ("nrrd", "nifti", "meta", "mrc", "den", "raw"):
    os.makedirs(d, exist_ok=True)

a = (np.arange(4 * 3 * 2) * 7 % 251).astype(np.uint8)
s16 = (np.arange(4 * 3 * 2) * 300 - 2000).astype("<i2")
f32 = (np.arange(4 * 3 * 2) / 7.0).astype("<f4")


def w(path, data):
    with open(path, "wb") as f:
        f.write(data)


w("nrrd/raw.nrrd", b"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 3 2\nspacings: 1 1 2\n"
  b"encoding: raw\n\n" + a.tobytes())
w("nrrd/gzip.nrrd", b"NRRD0005\n# c\ntype: short\ndimension: 3\nsizes: 4 3 2\n"
  b"space: left-posterior-superior\nspace directions: (0.5,0,0) (0,0.5,0) (0,0,5)\n"
  b"endian: little\nencoding: gzip\n\n" + gzip.compress(s16.tobytes(), mtime=0))
w("nrrd/text.nrrd", b"NRRD0004\ntype: float\ndimension: 3\nsizes: 2 2 2\nencoding: text\n\n"
  + b" ".join(b"%g" % v for v in range(8)) + b"\n")
w("nrrd/big.nrrd", b"NRRD0004\ntype: unsigned short\ndimension: 4\nsizes: 1 4 3 2\n"
  b"endian: big\nbyte skip: -1\nline skip: 0\nencoding: raw\n\n" + s16.astype(">u2").tobytes())


def nifti(dt, bitpix, data, slope=0.0, inter=0.0, big=False):
    e = ">" if big else "<"
    h = bytearray(348)
    struct.pack_into(e + "i", h, 0, 348)
    struct.pack_into(e + "8h", h, 40, 3, 4, 3, 2, 1, 1, 1, 1)
    struct.pack_into(e + "hh", h, 70, dt, bitpix)
    struct.pack_into(e + "8f", h, 76, 1, 1.5, 1.5, 3.0, 1, 1, 1, 1)
    struct.pack_into(e + "f", h, 108, 352.0)
    struct.pack_into(e + "ff", h, 112, slope, inter)
    h[344:348] = b"n+1\0"
    return bytes(h) + b"\0" * 4 + data


w("nifti/u8.nii", nifti(2, 8, a.tobytes()))
w("nifti/i16slope.nii", nifti(4, 16, s16.tobytes(), 2.0, -5.0))
w("nifti/f32big.nii", nifti(16, 32, f32.astype(">f4").tobytes(), big=True))
w("nifti/u8.nii.gz", gzip.compress(nifti(2, 8, a.tobytes()), mtime=0))

w("meta/a.mha", b"ObjectType = Image\nNDims = 3\nDimSize = 4 3 2\nElementSpacing = 1 1 2\n"
  b"ElementType = MET_UCHAR\nElementDataFile = LOCAL\n" + a.tobytes())
w("meta/z.mha", b"ObjectType = Image\nNDims = 3\nBinaryDataByteOrderMSB = False\n"
  b"CompressedData = True\nDimSize = 4 3 2\nElementType = MET_SHORT\n"
  b"ElementDataFile = LOCAL\n" + zlib.compress(s16.tobytes()))

# MRC2014, mode 2, axes permuted (MAPC/MAPR/MAPS = 2,1,3), 8 bytes of
# extended header, little-endian machine stamp.
h = bytearray(1024)
struct.pack_into("<3i", h, 0, 4, 3, 2)
struct.pack_into("<i", h, 12, 2)
struct.pack_into("<3i", h, 16, 0, -1, 0)
struct.pack_into("<3i", h, 28, 4, 3, 2)
struct.pack_into("<6f", h, 40, 4, 3, 4, 90, 90, 90)
struct.pack_into("<3i", h, 64, 2, 1, 3)
struct.pack_into("<i", h, 92, 8)
h[208:212] = b"MAP "
h[212:216] = bytes([0x44, 0x44, 0, 0])
w("mrc/perm.mrc", bytes(h) + b"\0" * 8 + f32.tobytes())

# VolPack .den: map_version, orig/extr/map min/max/len per axis, warps, length.
axes = struct.pack("<9h", 0, 0, 0, 3, 2, 1, 4, 3, 2)
w("den/tiny.den", struct.pack("<h", 1) + axes * 3 + struct.pack("<h", 0)
  + struct.pack("<i", 24) + a.tobytes())

w("raw/a.raw", b"\0" * 4 + (np.arange(7 * 5 * 3) * 13).astype(">i2").tobytes())


def png(path, w, h, color_type, depth, rows, palette=None):
    def chunk(kind, body):
        return (struct.pack(">I", len(body)) + kind + body
                + struct.pack(">I", zlib.crc32(kind + body) & 0xffffffff))
    raw = b"".join(b"\0" + r for r in rows)
    data = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, depth,
                                                             color_type, 0, 0, 0))
    if palette:
        data += chunk(b"PLTE", palette)
    data += chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b"")
    w_ = open(path, "wb")
    w_.write(data)
    w_.close()


os.makedirs("png", exist_ok=True)
png("png/gray8.png", 4, 3, 0, 8, [bytes([x * 60 + y for x in range(4)]) for y in range(3)])
png("png/rgba16.png", 2, 2, 6, 16, [struct.pack(">8H", *range(y, y + 8)) for y in range(2)])
png("png/pal4.png", 4, 2, 3, 4, [b"\x01\x23", b"\x32\x10"], palette=b"\0\0\0\xff\0\0\0\xff\0\0\0\xff")
# The .vwc seed (seeds/cache/sphere6.vwc) is written by the tool itself:
#   voxwarp phantom sphere --size 6 -o s6.nrrd && voxwarp prep s6.nrrd -o sphere6.vwc


def dicom(path, explicit=True, rows=3, cols=4):
    """One CT slice: PS3.10 preamble, file meta group, data set."""
    def el(g, e, vr, val, expl):
        if len(val) & 1:
            val += b"\0" if vr == b"UI" else b" "
        head = struct.pack("<HH", g, e)
        if expl or g == 2:
            if vr in (b"OB", b"OW", b"SQ", b"UN"):
                return head + vr + b"\0\0" + struct.pack("<I", len(val)) + val
            return head + vr + struct.pack("<H", len(val)) + val
        return head + struct.pack("<I", len(val)) + val
    syntax = b"1.2.840.10008.1.2.1" if explicit else b"1.2.840.10008.1.2"
    meta = (el(2, 1, b"OB", b"\0\1", True) + el(2, 2, b"UI", b"1.2.840.10008.5.1.4.1.1.2", True)
            + el(2, 3, b"UI", b"1.2.3.4", True) + el(2, 0x10, b"UI", syntax, True))
    us = lambda g, e, v: el(g, e, b"US", struct.pack("<H", v), explicit)
    ds = (el(8, 0x60, b"CS", b"CT", explicit) + el(0x20, 0xE, b"UI", b"1.2.3.9", explicit)
          + el(0x20, 0x13, b"IS", b"1", explicit)
          + el(0x20, 0x32, b"DS", b"-10\\-20\\30.5", explicit)
          + el(0x20, 0x37, b"DS", b"1\\0\\0\\0\\1\\0", explicit)
          + us(0x28, 2, 1) + el(0x28, 4, b"CS", b"MONOCHROME2", explicit)
          + us(0x28, 0x10, rows) + us(0x28, 0x11, cols)
          + el(0x28, 0x30, b"DS", b"0.7\\0.8", explicit)
          + us(0x28, 0x100, 16) + us(0x28, 0x101, 12) + us(0x28, 0x102, 11) + us(0x28, 0x103, 1)
          + el(0x28, 0x1052, b"DS", b"-1024", explicit) + el(0x28, 0x1053, b"DS", b"1", explicit)
          + el(0x7FE0, 0x10, b"OW", struct.pack("<%dh" % (rows * cols),
                                                 *range(0, 50 * rows * cols, 50)), explicit))
    w(path, b"\0" * 128 + b"DICM" + el(2, 0, b"UL", struct.pack("<I", len(meta)), True)
      + meta + ds)


os.makedirs("dicom", exist_ok=True)
dicom("dicom/explicit.dcm")
dicom("dicom/implicit.dcm", explicit=False)
