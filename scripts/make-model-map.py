#!/usr/bin/env python3
"""Computes tests/data/model/1orc_map.ccp4, the electron density of the
atomic model tests/data/model/1orc.pdb, with gemmi (run once; its output is
committed).  Usage, from the repository root, with gemmi installed in a
virtual environment outside the repository:

    python3 -m venv /tmp/gv && /tmp/gv/bin/pip install gemmi
    /tmp/gv/bin/python scripts/make-model-map.py

The density is gemmi's real-space DensityCalculatorX (IT92 X-ray form
factors, every atom a sum of Gaussians) of the model's first conformation
(alternative locations after the first removed, occupancies set to 1) with
every B factor set to B_ISO, so that each atom is its own peak: the test
that atoms land on the density (tests/test_scanconv.c) needs one local
maximum per atom.  The grid is SPACING Angstrom per voxel in a P1 cell of
CELL Angstrom (so no symmetry mate adds density), cut to the model's box
plus MARGIN Angstrom on every side.  The file says where that box is the
way maps do: the cell and its sampling (MX MY MZ) give the spacing,
NCSTART NRSTART NSSTART the index of the first voxel; the ORIGIN words
are 0."""
import math
import os
import sys

import gemmi

SPACING = 0.5   # Angstrom per voxel
CELL = 80.0     # Angstrom, the P1 cell the grid samples (160 voxels)
MARGIN = 3.0    # Angstrom around the model's box
B_ISO = 2.0     # Angstrom^2, every atom's B factor for the map

HERE = os.path.dirname(os.path.abspath(__file__))
MODEL = os.path.join(HERE, '..', 'tests', 'data', 'model', '1orc.pdb')
OUT = os.path.join(HERE, '..', 'tests', 'data', 'model', '1orc_map.ccp4')


def main():
    st = gemmi.read_structure(MODEL)
    st.remove_alternative_conformations()
    st.remove_hydrogens()
    for res in st[0].all():
        res.atom.b_iso = B_ISO
        res.atom.occ = 1.0
    st.cell = gemmi.UnitCell(CELL, CELL, CELL, 90, 90, 90)
    st.spacegroup_hm = 'P 1'
    st.setup_cell_images()
    pos = [cra.atom.pos for cra in st[0].all()]
    lo = [min(p[a] for p in pos) - MARGIN for a in range(3)]
    hi = [max(p[a] for p in pos) + MARGIN for a in range(3)]
    # the cell is periodic: the box may start below 0; it must only be
    # smaller than the cell, far enough from its images
    if max(h - l for l, h in zip(lo, hi)) > CELL / 2:
        sys.exit('the model does not fit in the %g A cell' % CELL)

    dc = gemmi.DensityCalculatorX()
    dc.d_min = 2 * SPACING  # the grid spacing is d_min / (2 rate)
    dc.rate = 1.0
    dc.blur = 0
    dc.cutoff = 1e-5
    n = int(round(CELL / SPACING))
    dc.grid.setup_from(st)
    dc.grid.set_size(n, n, n)
    dc.put_model_density_on_grid(st[0])

    m = gemmi.Ccp4Map()
    m.grid = dc.grid
    m.update_ccp4_header(2, True)
    # the box in fractional coordinates; set_extent writes NCSTART.. and
    # keeps only the voxels inside it
    box = gemmi.FractionalBox()
    for p in (lo, hi):
        box.extend(gemmi.Fractional(p[0] / CELL, p[1] / CELL, p[2] / CELL))
    m.set_extent(box)
    m.write_ccp4_map(OUT)
    first = [m.header_i32(5 + a) for a in range(3)]
    size = [m.header_i32(1 + a) for a in range(3)]
    print('%s: %s voxels, start %s, %g A per voxel, %d atoms' %
          (os.path.relpath(OUT), size, first, SPACING, len(pos)))


if __name__ == '__main__':
    main()
