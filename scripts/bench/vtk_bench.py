#!/usr/bin/python3
"""vtk_bench.py - the benchmark's rotation rendered by VTK's CPU ray caster
(vtkFixedPointVolumeRayCastMapper, multithreaded), doing the work the
shear-warp drivers do: the same 8-bit volume, scalar opacity ramp x
gradient-opacity ramp, shading on (one white directional light fixed to the
volume), parallel projection, the same image size and the same views
(voxwarp's camera convention), rendered offscreen (run it under xvfb-run
where there is no display).

Timing: the first Render() builds VTK's gradient and shading tables (its
"precompute", reported with the first frame included); each Render() after
it is timed.  Same options and output format as the C drivers
(scripts/bench/bench_common.h); --threads sets the mapper's thread count.

Needs Debian's python3-vtk9 (run with /usr/bin/python3)."""

import argparse
import math
import resource
import sys
import time

try:
    import vtk
except ImportError:
    sys.stderr.write("vtk_bench.py: python3-vtk9 is not installed\n")
    sys.exit(3)


def floats(s, n=None):
    v = [float(t) for t in s.split(",")]
    if n is not None and len(v) != n:
        raise argparse.ArgumentTypeError("expected %d numbers" % n)
    return v


def ints(s):
    return [int(t) for t in s.split(",")]


def ramp(s):
    pts = []
    for tok in s.split(","):
        x, a = tok.split(":")
        pts.append((float(x), float(a)))
    return pts


def parse():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--input", required=True)
    p.add_argument("--offset", type=int, default=0)
    p.add_argument("--dim", type=lambda s: [int(x) for x in floats(s, 3)], required=True)
    p.add_argument("--spacing", type=lambda s: floats(s, 3), default=[1.0, 1.0, 1.0])
    p.add_argument("--ramp", type=ramp, required=True)
    p.add_argument("--gradient-ramp", type=ramp, required=True)
    p.add_argument("--color", choices=["gray", "rgb"], default="gray")
    p.add_argument("--material", type=lambda s: floats(s, 3), default=[1.0, 1.0, 1.0])
    p.add_argument("--ka", type=float, default=0.2)
    p.add_argument("--kd", type=float, default=0.6)
    p.add_argument("--ks", type=float, default=0.3)
    p.add_argument("--shininess", type=float, default=10.0)
    p.add_argument("--light", type=lambda s: floats(s, 3), default=[0.3, 0.3, 1.0])
    # VTK's ray caster has no settable thresholds; accepted and ignored so
    # that every program takes the same command line.
    p.add_argument("--early-termination", type=float, default=0.95)
    p.add_argument("--min-opacity", type=float, default=0.05)
    p.add_argument("--sizes", type=ints, default=[256])
    p.add_argument("--threads", type=ints, default=[2])
    p.add_argument("--views", type=int, default=36)
    p.add_argument("--elevation", type=float, default=20.0)
    p.add_argument("--up", type=int, choices=[0, 1, 2], default=2)
    p.add_argument("--zoom", type=float, default=1.0)
    p.add_argument("--save-view", type=int, default=-1)
    p.add_argument("--save")
    p.add_argument("--warmup", type=int, default=1)
    return p.parse_args()


def rotation(azimuth, elevation, up):
    """Rows of voxwarp's object-to-eye rotation (include/voxwarp.h, vw_view):
    screen right, screen up, toward the viewer, in object axes."""
    r, f = (up + 1) % 3, (up + 2) % 3
    B = [[0.0] * 3 for _ in range(3)]
    B[0][r], B[1][up], B[2][f] = 1.0, 1.0, -1.0
    az, el = math.radians(-azimuth), math.radians(elevation)
    Ry = [[math.cos(az), 0, math.sin(az)], [0, 1, 0], [-math.sin(az), 0, math.cos(az)]]
    Rx = [[1, 0, 0], [0, math.cos(el), -math.sin(el)], [0, math.sin(el), math.cos(el)]]

    def mul(a, b):
        return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]

    return mul(Rx, mul(Ry, B))


def read_u8(path, dim, spacing, offset=0):
    """An 8-bit volume of `dim` voxels in file (= index) order, after
    `offset` header bytes: the reader, updated."""
    reader = vtk.vtkImageReader2()
    reader.SetFileName(path)
    reader.SetFileDimensionality(3)
    reader.SetHeaderSize(offset)
    reader.SetDataScalarTypeToUnsignedChar()
    reader.SetNumberOfScalarComponents(1)
    reader.SetDataExtent(0, dim[0] - 1, 0, dim[1] - 1, 0, dim[2] - 1)
    reader.SetDataSpacing(*spacing)
    reader.SetDataOrigin(0, 0, 0)
    reader.FileLowerLeftOn()  # file order = index order, no row flip
    reader.Update()
    return reader


def center_radius(dim, spacing):
    """The center of the box of voxel centers and its bounding radius."""
    center = [0.5 * (d - 1) * s for d, s in zip(dim, spacing)]
    radius = 0.5 * math.sqrt(sum(((d - 1) * s) ** 2 for d, s in zip(dim, spacing)))
    return center, radius


def scene(port, prop, spacing, threads=None):
    """The fixed-point ray caster over `port` with one sample per voxel (the
    smallest spacing) and one ray per pixel, in a volume with `prop`, in a
    renderer on a black background without automatic lights, in an
    offscreen window: (mapper, renderer, window)."""
    mapper = vtk.vtkFixedPointVolumeRayCastMapper()
    mapper.SetInputConnection(port)
    mapper.AutoAdjustSampleDistancesOff()
    mapper.LockSampleDistanceToInputSpacingOff()
    mapper.SetSampleDistance(min(spacing))  # one sample per voxel, like the slices
    mapper.SetImageSampleDistance(1.0)
    if threads is not None:
        mapper.SetNumberOfThreads(threads)
    volume = vtk.vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)
    ren = vtk.vtkRenderer()
    ren.AddVolume(volume)
    ren.SetBackground(0, 0, 0)
    ren.AutomaticLightCreationOff()
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.AddRenderer(ren)
    return mapper, ren, win


def volume_light(ren, center, radius, R0, l_eye):
    """A white directional light fixed to the volume (as the precomputed
    shading), toward eye direction l_eye of the view with rotation R0."""
    L = [sum(R0[k][c] * l_eye[k] for k in range(3)) for c in range(3)]
    n = math.sqrt(sum(v * v for v in L))
    light = vtk.vtkLight()
    light.SetLightTypeToSceneLight()
    light.PositionalOff()
    light.SetColor(1, 1, 1)
    light.SetFocalPoint(*center)
    light.SetPosition(*[c + 4 * radius * v / n for c, v in zip(center, L)])
    ren.AddLight(light)


def save_png(win, path):
    """The window's image to a PNG file."""
    grab = vtk.vtkWindowToImageFilter()
    grab.SetInput(win)
    grab.ReadFrontBufferOff()
    grab.Update()
    png = vtk.vtkPNGWriter()
    png.SetFileName(path)
    png.SetInputConnection(grab.GetOutputPort())
    png.Write()


def main():
    a = parse()
    nx, ny, nz = a.dim
    reader = read_u8(a.input, a.dim, a.spacing, a.offset)

    opacity = vtk.vtkPiecewiseFunction()
    for x, y in a.ramp:
        opacity.AddPoint(x, y)
    gradient = vtk.vtkPiecewiseFunction()
    for x, y in a.gradient_ramp:
        gradient.AddPoint(x, y)
    prop = vtk.vtkVolumeProperty()
    if a.color == "rgb":
        color = vtk.vtkColorTransferFunction()
        color.AddRGBPoint(0, *a.material)
        color.AddRGBPoint(255, *a.material)
        prop.SetColor(color)
    else:
        gray = vtk.vtkPiecewiseFunction()
        gray.AddPoint(0, a.material[0])
        gray.AddPoint(255, a.material[0])
        prop.SetColor(gray)
    prop.SetScalarOpacity(opacity)
    prop.SetGradientOpacity(gradient)
    prop.SetScalarOpacityUnitDistance(min(a.spacing))
    prop.SetInterpolationTypeToLinear()
    prop.ShadeOn()
    prop.SetAmbient(a.ka)
    prop.SetDiffuse(a.kd)
    prop.SetSpecular(a.ks)
    prop.SetSpecularPower(a.shininess)

    mapper, ren, win = scene(reader.GetOutputPort(), prop, a.spacing)
    center, radius = center_radius(a.dim, a.spacing)
    volume_light(ren, center, radius, rotation(0.0, a.elevation, a.up), a.light)

    cam = ren.GetActiveCamera()
    cam.ParallelProjectionOn()

    def set_view(azimuth, size):
        R = rotation(azimuth, a.elevation, a.up)
        cam.SetFocalPoint(*center)
        cam.SetPosition(*[c + 4 * radius * v for c, v in zip(center, R[2])])
        cam.SetViewUp(*R[1])
        cam.SetParallelScale(radius / a.zoom)  # half the image height
        cam.SetClippingRange(2 * radius, 6 * radius)

    def render():
        win.Render()
        if hasattr(win, "WaitForCompletion"):
            win.WaitForCompletion()

    print("program vtk")
    print("voxels 0 %d" % (nx * ny * nz))
    first = True
    for threads in a.threads:
        mapper.SetNumberOfThreads(threads)
        for size in a.sizes:
            win.SetSize(size, size)
            set_view(0.0, size)
            for w in range(max(a.warmup, 1)):
                t0 = time.perf_counter()
                render()
                t1 = time.perf_counter()
                if first:
                    print("precompute_ms %.3f first_render_ms %.3f" %
                          ((t1 - t0) * 1e3, (t1 - t0) * 1e3))
                    first = False
            for v in range(a.views):
                set_view(360.0 * v / a.views, size)
                t0, c0 = time.perf_counter(), time.process_time()
                render()
                t1, c1 = time.perf_counter(), time.process_time()
                print("frame %d %d %d %.3f %.3f" % (size, threads, v, (t1 - t0) * 1e3,
                                                    (c1 - c0) * 1e3))
                if v == a.save_view and a.save:
                    save_png(win, "%s_%d.png" % (a.save, size))
            sys.stdout.flush()
    print("maxrss_kb %d" % resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)


if __name__ == "__main__":
    main()
