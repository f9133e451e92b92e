#!/usr/bin/python3
# Makes tests/data/tiny.vdb (used by tests/test_stack.c): one float grid
# "density", voxel size 0.5, active voxels (i, j, k) in 0..4 x 0..3 x 0..2
# holding 1 + i + 10 j + 100 k.  Needs Debian's python3-openvdb (10.0);
# run with /usr/bin/python3.  Not run by the tests: the file is committed.
import pyopenvdb as vdb

g = vdb.FloatGrid()
a = g.getAccessor()
for i in range(5):
    for j in range(4):
        for k in range(3):
            a.setValueOn((i, j, k), float(1 + i + 10 * j + 100 * k))
g.name = "density"
g.transform = vdb.createLinearTransform(voxelSize=0.5)
vdb.write("tiny.vdb", grids=[g])
