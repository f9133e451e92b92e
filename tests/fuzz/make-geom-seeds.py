#!/usr/bin/env python3
"""Writes the small, valid seed files of the geometry fuzzers (targets mol
and mesh of scripts/fuzz.sh) under tests/fuzz/seeds/: a PDB with an
alternative location and CONECT records, an mmCIF atom table with two
models, binary and ASCII STL, and an OBJ with a quad and negative
indices."""
import os
import struct

os.chdir(os.path.join(os.path.dirname(os.path.abspath(__file__)), "seeds"))
for d in ("mol", "mesh"):
    os.makedirs(d, exist_ok=True)


def w(path, data):
    with open(path, "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


def pdb_atom(rec, serial, name, alt, x, y, z, el):
    return "%-6s%5d %-4s%1sALA A   1    %8.3f%8.3f%8.3f  1.00 10.00          %2s\n" % (
        rec, serial, name, alt, x, y, z, el)


w("mol/alt.pdb", "HEADER    SEED\nMODEL        1\n"
  + pdb_atom("ATOM", 1, " N", " ", -1.2, 0.1, 0.0, "N")
  + pdb_atom("ATOM", 2, " CA", " ", 0.2, 0.3, 0.1, "C")
  + pdb_atom("ATOM", 3, " CB", "A", 0.9, -1.0, 0.4, "C")
  + pdb_atom("ATOM", 4, " CB", "B", 0.8, -1.1, -0.5, "C")
  + pdb_atom("HETATM", 5, "FE", " ", 3.0, 2.0, 1.0, "")
  + "CONECT    2    1    3\nCONECT    5    2\nENDMDL\nMODEL        2\n"
  + pdb_atom("ATOM", 1, " N", " ", 9.0, 9.0, 9.0, "N") + "ENDMDL\nEND\n")
w("mol/two_models.cif", """data_seed
#
loop_
_atom_site.group_PDB
_atom_site.id
_atom_site.type_symbol
_atom_site.label_atom_id
_atom_site.label_alt_id
_atom_site.Cartn_x
_atom_site.Cartn_y
_atom_site.Cartn_z
_atom_site.pdbx_PDB_model_num
ATOM 1 N N . -1.2 0.1 0.0 1
ATOM 2 C CA . 0.2 0.3 0.1 1
ATOM 3 O "O'" A 1.0 1.2 -0.3 1
ATOM 4 O "O'" B 1.1 1.3 -0.2 1
ATOM 5 N N . 5 5 5 2
#
""")
tris = [((0, 0, 0), (2, 0, 0), (0, 2, 0)), ((0, 0, 0), (0, 2, 0), (0, 0, 2)),
        ((0, 0, 0), (0, 0, 2), (2, 0, 0)), ((2, 0, 0), (0, 0, 2), (0, 2, 0))]
b = bytearray(b"seed binary STL".ljust(80, b" "))
b += struct.pack("<I", len(tris))
for t in tris:
    b += struct.pack("<3f", 0, 0, 0)
    for v in t:
        b += struct.pack("<3f", *v)
    b += struct.pack("<H", 0)
w("mesh/tetra.stl", bytes(b))
s = "solid tetra\n"
for t in tris:
    s += " facet normal 0 0 0\n  outer loop\n"
    for v in t:
        s += "   vertex %g %g %g\n" % v
    s += "  endloop\n endfacet\n"
w("mesh/tetra_ascii.stl", s + "endsolid tetra\n")
w("mesh/quad.obj", "# seed\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nv 0 0 2\nvt 0 0\n"
  "vn 0 0 1\nf 1/1/1 2/1/1 3/1/1 4/1/1\nf -1 1 2\nf -1 2 3\nf -1 3 4\nf -1 4 1\n")
