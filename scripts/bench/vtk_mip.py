#!/usr/bin/python3
"""vtk_mip.py - VTK's maximum intensity projection for the projection-mode
benchmark (scripts/bench-modes.sh): vtkFixedPointVolumeRayCastMapper in
MIP blend mode, over the 8-bit prepared values modes_driver dumps, gray
ramp, parallel projection, one sample per voxel, at the views of
modes_driver (azimuth 360 k / VIEWS, elevation 20, up +z), offscreen.

Prints "frame VIEW ms" per view (wall time of Render(), after a first
render that builds VTK's tables).  --threads sets the mapper's threads."""

import argparse
import math
import sys
import time

sys.path.insert(0, __file__.rsplit("/", 1)[0])
try:
    import vtk
    from vtk_bench import center_radius, read_u8, rotation, scene
except ImportError:
    sys.stderr.write("vtk_mip.py: python3-vtk9 is not installed\n")
    sys.exit(3)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--input", required=True)
    p.add_argument("--dim", required=True)
    p.add_argument("--spacing", default="1,1,1")
    p.add_argument("--size", type=int, default=256)
    p.add_argument("--views", type=int, default=12)
    p.add_argument("--threads", type=int, default=1)
    a = p.parse_args()
    dim = [int(x) for x in a.dim.split(",")]
    sp = [float(x) for x in a.spacing.split(",")]
    reader = read_u8(a.input, dim, sp)
    gray = vtk.vtkPiecewiseFunction()
    gray.AddPoint(0, 0.0)
    gray.AddPoint(255, 1.0)
    opacity = vtk.vtkPiecewiseFunction()
    opacity.AddPoint(0, 1.0)
    opacity.AddPoint(255, 1.0)
    prop = vtk.vtkVolumeProperty()
    prop.SetColor(gray)
    prop.SetScalarOpacity(opacity)
    prop.SetInterpolationTypeToLinear()
    prop.ShadeOff()
    mapper, ren, win = scene(reader.GetOutputPort(), prop, sp, a.threads)
    mapper.SetBlendModeToMaximumIntensity()
    win.SetSize(a.size, a.size)
    cam = ren.GetActiveCamera()
    cam.ParallelProjectionOn()
    center, radius = center_radius(dim, sp)

    def set_view(azimuth):
        R = rotation(azimuth, 20.0, 2)
        cam.SetFocalPoint(*center)
        cam.SetPosition(*[c + 4 * radius * v for c, v in zip(center, R[2])])
        cam.SetViewUp(*R[1])
        cam.SetParallelScale(radius)
        cam.SetClippingRange(2 * radius, 6 * radius)

    set_view(0.0)
    win.Render()
    for v in range(a.views):
        set_view(360.0 * v / a.views)
        t0 = time.perf_counter()
        win.Render()
        print("frame %d %.3f" % (v, (time.perf_counter() - t0) * 1e3))
    sys.stdout.flush()


if __name__ == "__main__":
    main()
