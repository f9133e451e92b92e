#!/usr/bin/python3
"""vtk_persp.py - VTK's cost of perspective for the perspective benchmark
(scripts/bench-persp.sh): vtkFixedPointVolumeRayCastMapper over the 8-bit
prepared values (window units x 255, as modes_driver dumps them), shaded
(one white directional light fixed to the volume), opacity = value ramp x
gradient ramp with voxwarp's ramp points (value ramp in window units,
gradient ramp in units of the 99th percentile of the nonzero gradient
magnitudes, voxwarp's automatic normalization), one sample per voxel, at
the views of `voxwarp rotate --frames VIEWS --elevation 20`, orthographic
and perspective interleaved view by view, offscreen.

The perspective camera is voxwarp's (include/voxwarp.h,
vw_view_perspective): vertical view angle FOV, the eye at R / sin(FOV / 2)
from the volume center (R the bounding radius of the voxel centers), so
that the bounding sphere's outline fills the image as in the orthographic
view.

Prints "frame ortho|persp VIEW WALL_MS CPU_MS" per view, after a first
render of each projection that builds VTK's tables.  --threads sets the
mapper's threads (the voxwarp rows run one)."""

import argparse
import math
import sys
import time

sys.path.insert(0, __file__.rsplit("/", 1)[0])
try:
    import vtk
    from vtk_bench import center_radius, ramp, read_u8, rotation, save_png, scene, volume_light
except ImportError:
    sys.stderr.write("vtk_persp.py: python3-vtk9 is not installed\n")
    sys.exit(3)


def gradient_p99(port):
    """The 99th percentile of the nonzero gradient magnitudes (value units
    per physical unit), from a 4096-bin histogram."""
    g = vtk.vtkImageGradientMagnitude()
    g.SetInputConnection(port)
    g.SetDimensionality(3)
    g.HandleBoundariesOn()
    g.Update()
    lo, hi = g.GetOutput().GetScalarRange()
    if hi <= 0:
        return 1.0
    nb = 4096
    acc = vtk.vtkImageAccumulate()
    acc.SetInputConnection(g.GetOutputPort())
    acc.SetComponentExtent(0, nb - 1, 0, 0, 0, 0)
    acc.SetComponentOrigin(0, 0, 0)
    acc.SetComponentSpacing(hi / (nb - 1), 1, 1)
    acc.Update()
    h = acc.GetOutput().GetPointData().GetScalars()
    counts = [h.GetTuple1(b) for b in range(nb)]
    total = sum(counts[1:])
    if total <= 0:
        return 1.0
    run = 0.0
    for b in range(1, nb):
        run += counts[b]
        if run >= 0.99 * total:
            return b * hi / (nb - 1)
    return hi


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--input", required=True)
    p.add_argument("--dim", required=True)
    p.add_argument("--spacing", default="1,1,1")
    p.add_argument("--ramp", type=ramp, required=True, help="X:A,... in window units")
    p.add_argument("--gradient-ramp", type=ramp, required=True,
                   help="X:A,... in units of the 99th-percentile gradient")
    p.add_argument("--size", type=int, default=256)
    p.add_argument("--views", type=int, default=16)
    p.add_argument("--elevation", type=float, default=20.0)
    p.add_argument("--fov", type=float, default=40.0)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--save", help="PREFIX: view 0 to PREFIX_ortho.png, PREFIX_persp.png")
    a = p.parse_args()
    dim = [int(x) for x in a.dim.split(",")]
    sp = [float(x) for x in a.spacing.split(",")]
    reader = read_u8(a.input, dim, sp)
    gmax = gradient_p99(reader.GetOutputPort())

    opacity = vtk.vtkPiecewiseFunction()
    for x, y in a.ramp:
        opacity.AddPoint(255 * x, y)
    gradient = vtk.vtkPiecewiseFunction()
    for x, y in a.gradient_ramp:
        gradient.AddPoint(gmax * x, y)
    gray = vtk.vtkPiecewiseFunction()
    gray.AddPoint(0, 1.0)
    gray.AddPoint(255, 1.0)
    prop = vtk.vtkVolumeProperty()
    prop.SetColor(gray)
    prop.SetScalarOpacity(opacity)
    prop.SetGradientOpacity(gradient)
    prop.SetScalarOpacityUnitDistance(min(sp))
    prop.SetInterpolationTypeToLinear()
    prop.ShadeOn()
    mapper, ren, win = scene(reader.GetOutputPort(), prop, sp, a.threads)
    center, radius = center_radius(dim, sp)
    volume_light(ren, center, radius, rotation(0.0, a.elevation, 2), (0.3, 0.3, 1.0))
    win.SetSize(a.size, a.size)
    cam = ren.GetActiveCamera()
    persp_dist = radius / math.sin(math.radians(a.fov) / 2)

    def set_view(azimuth, persp):
        R = rotation(azimuth, a.elevation, 2)
        dist = persp_dist if persp else 4 * radius
        cam.SetParallelProjection(0 if persp else 1)
        cam.SetViewAngle(a.fov)
        cam.SetParallelScale(radius)
        cam.SetFocalPoint(*center)
        cam.SetPosition(*[c + dist * v for c, v in zip(center, R[2])])
        cam.SetViewUp(*R[1])
        cam.SetClippingRange(max(dist - 1.01 * radius, 1e-3 * radius), dist + 1.01 * radius)

    for persp in (0, 1):
        set_view(0.0, persp)
        win.Render()
    for v in range(a.views):
        for persp in (0, 1):
            set_view(360.0 * v / a.views, persp)
            t0, c0 = time.perf_counter(), time.process_time()
            win.Render()
            t1, c1 = time.perf_counter(), time.process_time()
            print("frame %s %d %.3f %.3f" % ("persp" if persp else "ortho", v, (t1 - t0) * 1e3,
                                            (c1 - c0) * 1e3))
            if v == 0 and a.save:
                save_png(win, "%s_%s.png" % (a.save, "persp" if persp else "ortho"))
    sys.stdout.flush()


if __name__ == "__main__":
    main()
