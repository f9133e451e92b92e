#!/usr/bin/env python3
"""run.py - the full side-by-side benchmark (called by scripts/bench.sh).

Every configuration (volume x gray/RGB x thresholds) is measured by each
program in turn (VolPack, voxwarp, VTK, then the next configuration), and
the whole sweep is repeated --reps times, so that machine drift hits every
program alike.  Each program run precomputes once and renders the 36 views
at 256x256 and 512x512 (voxwarp with 1 and 2 threads); the frame times of
all repetitions are pooled.  The full run also times the end-to-end
`voxwarp rotate` job (--mode rotate: only that); --mode scale renders a
family of synthesized volumes (Marschner-Lobb, 128^3..512^3) at image
sizes 256^2..2048^2 with voxwarp and VolPack and draws bench/scale.svg.

Each mode rewrites only its own sections of bench/results.md (Markdown):
the sections of the other modes, any section it does not know and
everything from a "# Other measurements" heading on are kept as they are
in the file.  Raw records go to build/bench/raw*.json.  Standard library
only."""

import argparse
import json
import math
import os
import platform
import resource
import shutil
import shlex
import statistics
import subprocess
import sys
import time

# The transfer functions, in the 8-bit units of the written volumes (value
# 0..255; |grad f| in value units per voxel, central difference / 2).
VOLUMES = {
    "brainsmall": dict(desc="MRI head, VolPack's demo volume", up=0,
                       ramp="0:0,24:1", gramp="0:0,5:0,20:1"),
    "ch2": dict(desc="Colin27 T1 MRI", up=2, ramp="20:0,50:1", gramp="0:0,5:0,20:1"),
    "lung1": dict(desc="chest CT, -1000..1000 HU window", up=2,
                  ramp="80:0,110:1", gramp="0:0,5:0,20:1"),
    "ml256": dict(desc="Marschner-Lobb, isosurface 0.5", up=2,
                  ramp="108:0,128:1,148:0", gramp="0:0,1:0,4:1"),
}
COMMON = ["--views", "36", "--elevation", "20", "--sizes", "256,512",
          "--material", "1,0.85,0.7", "--ka", "0.2", "--kd", "0.6", "--ks", "0.3",
          "--shininess", "10", "--light", "0.3,0.3,1"]
THRESHOLDS = [(0.95, 0.05), (1.0, 0.0)]
COLORS = ["gray", "rgb"]
SIZES = [256, 512]
SAVE_VIEW = 3  # azimuth 30 degrees: the view compared between programs


def parse_report(text):
    """A driver's report; a second mode's lines (prefixed camera_ or persp_,
    from voxwarp_driver --lighting both or --perspective FOV) as a record of
    their own, rec["camera"] or rec["persp"]."""
    rec = {"frames": {}, "psnr": {}}
    for mode in ("camera", "persp"):
        second = [line[len(mode) + 1:] for line in text.splitlines()
                  if line.startswith(mode + "_")]
        if second:
            rec[mode] = parse_report("\n".join(second))
    for line in text.splitlines():
        f = line.split()
        if not f:
            continue
        if f[0] == "program":
            rec["program"] = f[1]
        elif f[0] == "voxels":
            rec["voxels"] = int(f[1])
        elif f[0] == "precompute_ms":
            rec["precompute"] = {f[i].replace("_ms", ""): float(f[i + 1])
                                 for i in range(0, len(f) - 1, 2)}
        elif f[0] == "encoding_bytes":
            rec["encoding_bytes"] = int(f[1])
        elif f[0] == "table_ms":
            rec["table_ms"] = [float(x) for x in f[1:]]
        elif f[0] == "frame":
            key = "%s/%s" % (f[1], f[2])
            rec["frames"].setdefault(key, []).append(float(f[4]))
            if len(f) > 5:
                rec.setdefault("cpu", {}).setdefault(key, []).append(float(f[5]))
        elif f[0] == "psnr":
            rec["psnr"][f[1]] = float(f[2])
        elif f[0] == "maxrss_kb":
            rec["maxrss_kb"] = int(f[1])
        elif line.startswith("\tMaximum resident set size"):
            rec["time_maxrss_kb"] = int(f[-1])
    return rec


def run(cmd, log):
    t0 = time.time()
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    log.write("$ %s\n%s%s" % (" ".join(map(shlex.quote, cmd)), p.stdout, p.stderr))
    rec = parse_report(p.stdout + "\n" + p.stderr)
    if p.returncode != 0:
        # Keep going: one failing configuration must not lose the whole run.
        msg = (p.stderr.strip().splitlines() or ["exit status %d" % p.returncode])[-1]
        sys.stderr.write("bench: FAILED (%d): %s\n%s\n" % (p.returncode, " ".join(cmd), msg))
        rec = {"frames": {}, "psnr": {}, "failed": msg}
    rec["wall_s"] = time.time() - t0
    return rec


def machine():
    cpu = platform.processor() or "?"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = "?"
    try:
        for line in open("/proc/meminfo"):
            if line.startswith("MemTotal"):
                mem = "%.1f GB" % (int(line.split()[1]) / 1048576)
    except OSError:
        pass

    def out(cmd):
        try:
            return subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                                  text=True).stdout.strip()
        except OSError:
            return ""

    return dict(cpu=cpu, cores=os.cpu_count(), memory=mem, kernel=platform.release(),
                volpack=out(["dpkg-query", "-W", "-f=${Version}", "libvolpack1-dev"]) or "?",
                vtk=out(["dpkg-query", "-W", "-f=${Version}", "python3-vtk9"]) or "?",
                cc=out(["cc", "--version"]).splitlines()[0] if out(["cc", "--version"]) else "?",
                commit=out(["git", "rev-parse", "--short", "HEAD"]) or "?",
                load=load_average())


def stats(xs):
    return (statistics.median(xs), min(xs), max(xs)) if xs else None


def fmt_ms(s):
    return "%.2f (%.2f-%.2f)" % s if s else "n/a"


def ratio(a, b):
    return "%.2fx" % (a / b) if a and b else "n/a"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--root", required=True)
    ap.add_argument("--bin", required=True)
    ap.add_argument("--voxwarp", default="build/voxwarp", help="the command-line tool")
    ap.add_argument("--mode", choices=("full", "rotate", "scale", "lighting", "perspective"),
                    default="full")
    ap.add_argument("--fov", type=float, default=40, help="--perspective's field of view")
    ap.add_argument("--vtk-run", default="")
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--vtk-reps", type=int, default=1,
                    help="repetitions that include VTK (it takes most of the time)")
    ap.add_argument("--volumes", default="brainsmall,ch2,lung1,ml256")
    ap.add_argument("--no-vtk", action="store_true")
    ap.add_argument("--out", default="bench/results.md")
    a = ap.parse_args()
    os.chdir(a.root)
    started = time.time()
    sections = []
    if a.mode == "full":
        sections += full_run(a)
    if a.mode in ("full", "rotate"):
        sections += rotate_run(a)
    if a.mode == "scale":
        sections += scale_run(a)
    if a.mode == "lighting":
        sections += lighting_run(a)
    if a.mode == "perspective":
        sections += perspective_run(a)
    write_results(a.out, sections)
    sys.stderr.write("bench: wrote %s (%.0f s)\n" % (a.out, time.time() - started))


def full_run(a):
    """The side-by-side sweep; returns the results' header and sections."""
    vols = a.volumes.split(",")
    data_dir = os.path.join(a.bin, "data")
    img_dir = os.path.join(a.bin, "images")
    os.makedirs(img_dir, exist_ok=True)
    started = time.time()
    inputs = make_volumes(data_dir, vols)
    for name in vols:
        inputs[name] += ["--ramp", VOLUMES[name]["ramp"], "--gradient-ramp",
                         VOLUMES[name]["gramp"], "--up", str(VOLUMES[name]["up"])]

    timev = time_v()
    vtk = a.vtk_run.split() if a.vtk_run and not a.no_vtk else []
    records, failures = [], []
    log = open(os.path.join(a.bin, "run.log"), "w")
    for rep in range(a.reps):
        for vol, color, et, mo in each(vols, sizes=False):
            tag = "%s_%s_%g_%g" % (vol, color, et, mo)
            args = inputs[vol] + COMMON + ["--color", color, "--early-termination",
                                           str(et), "--min-opacity", str(mo)]
            vp_save = ["--save-view", str(SAVE_VIEW), "--save",
                       os.path.join(img_dir, "volpack_" + tag)] if rep == 0 else []
            vw_save = ["--save-view", str(SAVE_VIEW), "--save",
                       os.path.join(img_dir, "voxwarp_" + tag), "--reference",
                       os.path.join(img_dir, "volpack_" + tag)] if rep == 0 else []
            jobs = [("volpack", timev + [os.path.join(a.bin, "volpack_driver")] +
                     args + vp_save),
                    ("voxwarp", timev + [os.path.join(a.bin, "voxwarp_driver")] + args
                     + ["--threads", "1,2"] + vw_save)]
            if vtk and (et, mo) == THRESHOLDS[0] and rep < a.vtk_reps:
                save = ["--save-view", str(SAVE_VIEW), "--save",
                        os.path.join(img_dir, "vtk_%s_%s" % (vol, color))] \
                    if rep == 0 else []
                jobs.append(("vtk", vtk[:-1] + timev + [vtk[-1],
                             "scripts/bench/vtk_bench.py"] + args +
                             ["--threads", "2"] + save))
            for prog, cmd in jobs:
                rec = run(cmd, log)
                if "failed" in rec:
                    failures.append("%s %s %s ET %g/%g: %s" % (prog, vol, color, et, mo,
                                                               rec["failed"]))
                    continue
                rec.update(program=prog, volume=vol, color=color, et=et, mo=mo, rep=rep)
                records.append(rec)
                sys.stderr.write("bench: rep %d %-10s %-4s %.2f/%.2f %-7s %5.1f s\n" %
                                 (rep + 1, vol, color, et, mo, prog, rec["wall_s"]))
    log.close()
    m = machine()
    elapsed = time.time() - started
    with open(os.path.join(a.bin, "raw.json"), "w") as f:
        json.dump(dict(machine=m, records=records), f)
    return split_sections(write_markdown(records, vols, m, a.reps, min(a.reps, a.vtk_reps),
                                         elapsed, failures))


TITLE = "# voxwarp vs VolPack vs VTK: side-by-side benchmark"
OTHER = "# Other measurements"


def make_volumes(data_dir, names):
    """{name: driver arguments of its 8-bit file} (scripts/bench/mkvol.py)."""
    p = subprocess.run([sys.executable, "scripts/bench/mkvol.py", data_dir] + names,
                       stdout=subprocess.PIPE, text=True)
    if p.returncode != 0:
        raise SystemExit("run.py: the input volumes could not be made (see above)")
    inputs = {}
    for line in p.stdout.splitlines():
        name, path, dim, spacing = line.split()
        inputs[name] = ["--input", path, "--dim", dim, "--spacing", spacing]
    return inputs


def time_v():
    return ["/usr/bin/time", "-v"] if os.access("/usr/bin/time", os.X_OK) else []


def machine_line(m, load=True):
    return ("Machine: %s, %s cores, %s RAM, Linux %s, %s; VolPack %s, VTK %s "
            "(python3-vtk9)%s." %
            (m["cpu"], m["cores"], m["memory"], m["kernel"], m["cc"], m["volpack"], m["vtk"],
             "; load average at the end %s" % m["load"] if load else ""))


def load_average():
    try:
        return "%s / %s / %s (1 / 5 / 15 min)" % tuple(open("/proc/loadavg").read().split()[:3])
    except OSError:
        return "?"


def load_note(load):
    """A warning for the results when other work shared the cores."""
    try:
        busy = float(load.split()[0]) > 0.5 * (os.cpu_count() or 1)
    except (ValueError, IndexError):
        busy = False
    return (" The machine was shared and loaded during the run: the times are "
            "indicative (a quiet run gives lower ones); ratios measured in the same run "
            "are disturbed less." if busy else "")


# --- bench/results.md, section by section --------------------------------
#
# Every "## " heading starts a section; the lines before the first one are
# the header (the title and the full run's method).  A mode replaces the
# sections it writes (matched by heading) and keeps the others, so a
# --scale run does not lose the full run's tables and a section added by
# hand or another script stays.  Everything from "# Other measurements" on
# is kept verbatim.

def split_sections(lines):
    """[(heading or None for the header, [lines])] of Markdown lines."""
    out = [(None, [])]
    for line in "\n".join(lines).split("\n"):
        if line.startswith("## "):
            out.append((line[3:].strip(), []))
        out[-1][1].append(line)
    return out if out[0][1] else out[1:]


def write_results(path, new):
    old_text = open(path).read() if os.path.exists(path) else ""
    head, sep, other = old_text.partition("\n" + OTHER + "\n")
    if not sep and old_text.startswith(OTHER + "\n"):
        head, sep, other = "", "\n", old_text[len(OTHER) + 1:]
    old = split_sections(head.rstrip("\n").split("\n")) if head.strip() else []
    fresh = {h: body for h, body in new}
    # Headings run.py wrote before under other names: replaced by the new ones.
    renamed = {"Targets": "Goals"}
    seen, out = set(), []
    for h, body in old:
        key = renamed.get(h, h)
        if key in fresh and key not in seen:
            out.append((key, fresh[key]))
            seen.add(key)
        elif key not in fresh:
            out.append((h, body))
    for h, body in new:
        if h not in seen:
            # A new section: after the last kept section of its own mode (the
            # order of `new`), else at the end.
            pos = len(out)
            names = [x for x, _ in new]
            for k in range(len(out) - 1, -1, -1):
                if out[k][0] in names and names.index(out[k][0]) < names.index(h):
                    pos = k + 1
                    break
            out.insert(pos, (h, body))
            seen.add(h)
    if not out or out[0][0] is not None:
        out.insert(0, (None, [TITLE, ""]))
    text = "\n".join("\n".join(body).rstrip("\n") + "\n" for _, body in out)
    if sep:
        text += "\n" + OTHER + "\n" + other
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    with open(path + ".tmp", "w") as f:
        f.write(text)
    os.replace(path + ".tmp", path)


# --- per-view ("camera") lighting against the baked mode -------------------

def lighting_run(a):
    """The camera lighting mode against the baked one: the same sweep's
    volumes and views (ET 0.95 / min opacity 0.05, the default thresholds),
    gray and RGB, 1 and 2 threads, the two modes run one after the other
    for each configuration (so a ratio compares runs seconds apart), plus
    the precompute, the encodings' size and the per-frame table build."""
    vols = a.volumes.split(",")
    if "lung1" in vols and not os.path.exists("samples/lung1_image.nrrd"):
        vols.remove("lung1")  # offline: the other three
    data_dir = os.path.join(a.bin, "data")
    inputs = make_volumes(data_dir, vols)
    started = time.time()
    records = []
    log = open(os.path.join(a.bin, "lighting.log"), "w")
    et, mo = THRESHOLDS[0]
    for rep in range(a.reps):
        for vol in vols:
            for color in COLORS:
                for mode in ("both", "volpack"):
                    args = inputs[vol] + \
                        ["--ramp", VOLUMES[vol]["ramp"], "--gradient-ramp",
                         VOLUMES[vol]["gramp"], "--up", str(VOLUMES[vol]["up"])] + COMMON + \
                        ["--color", color, "--early-termination", str(et), "--min-opacity",
                         str(mo)]
                    if mode == "volpack":
                        # VolPack re-shading every frame (vpShadeTable, then the
                        # render): the peer of the camera mode, in the same run
                        cmd = [os.path.join(a.bin, "volpack_driver")] + args + \
                            ["--shade-per-frame"]
                    else:
                        # the two modes in one process, their frames
                        # interleaved in blocks of views
                        cmd = [os.path.join(a.bin, "voxwarp_driver")] + args + \
                            ["--threads", "1,2", "--no-breakdown", "--lighting", "both"]
                    rec = run(cmd, log)
                    if "failed" in rec:
                        continue
                    recs = {"volpack": rec} if mode == "volpack" else \
                        {"camera": rec.pop("camera", {"frames": {}}), "baked": rec}
                    for md, r in recs.items():
                        r.update(mode=md, volume=vol, color=color, rep=rep)
                        records.append(r)
                    sys.stderr.write("bench: lighting rep %d %-10s %-4s %-6s %5.1f s\n" %
                                     (rep + 1, vol, color, mode, rec["wall_s"]))
    log.close()
    m = machine()

    def sel(vol, color, mode):
        return [r for r in records if (r["volume"], r["color"], r["mode"]) == (vol, color, mode)]

    def med(vol, color, mode, key, field="frames"):
        xs = [x for r in sel(vol, color, mode) for x in r.get(field, {}).get(key, [])]
        return statistics.median(xs) if xs else None

    L = ["## Per-view (camera) lighting against the baked mode", ""]
    L.append("Measured by `scripts/bench.sh --lighting` (%d repetitions, %.0f s) at commit %s. "
             % (a.reps, time.time() - started, m["commit"]) + machine_line(m))
    L.append("")
    L.append("The sweep's volumes, transfer functions, 36 views and thresholds (ET 0.95 / min "
             "opacity 0.05); the camera mode with the same light, fixed to the volume (the "
             "same picture at view 0 and the same work as any one light). Per-frame time in "
             "ms, median over 36 views x %d repetitions, wall clock (`wall`) and, for one "
             "thread, the process CPU time (`cpu`, less disturbed by other load); `x` = camera "
             "/ baked. The two modes of a row ran in one process, in blocks of 4 views: "
             "each block in one mode, then in the other, the first mode alternating, so "
             "that a machine whose speed drifts shifts both alike." % a.reps)
    L.append("")
    L.append("| volume | color | size | baked 1t | camera 1t | x wall | x cpu | baked 2t | "
             "camera 2t | x 2t |")
    L.append("|---|---|---|---|---|---|---|---|---|---|")
    worst = []
    for vol in vols:
        for color in COLORS:
            for size in SIZES:
                k1, k2 = "%d/1" % size, "%d/2" % size
                b1, c1 = med(vol, color, "baked", k1), med(vol, color, "camera", k1)
                b2, c2 = med(vol, color, "baked", k2), med(vol, color, "camera", k2)
                bc, cc = med(vol, color, "baked", k1, "cpu"), med(vol, color, "camera", k1, "cpu")
                for x, y in ((c1, b1), (c2, b2), (cc, bc)):
                    if x and y:
                        worst.append(x / y)
                L.append("| %s | %s | %d | %s | %s | %s | %s | %s | %s | %s |" % (
                    vol, color, size, "%.2f" % b1 if b1 else "n/a", "%.2f" % c1 if c1 else "n/a",
                    ratio(c1, b1), ratio(cc, bc), "%.2f" % b2 if b2 else "n/a",
                    "%.2f" % c2 if c2 else "n/a", ratio(c2, b2)))
    if worst:
        L.append("")
        L.append("Ratio camera / baked: median %.2fx, largest %.2fx (goal <= 1.3x on every row)."
                 % (statistics.median(worst), max(worst)))
    L.append("")
    L.append("Precompute (vw_rle_classify, all cores; median over repetitions), encodings "
             "(the three axes together) per non-transparent voxel, and the shading table's "
             "build per frame (median of 31 builds, 1 and 2 threads) against the 512^2 frame "
             "(1 and 2 threads) of the same row:")
    L.append("")
    L.append("| volume | color | precompute baked ms | camera ms | x | bytes/voxel baked | "
             "camera | table 1t ms | of frame 1t | table 2t ms | of frame 2t |")
    L.append("|---|---|---|---|---|---|---|---|---|---|---|")
    for vol in vols:
        for color in COLORS:
            pre = {}
            bpv = {}
            for mode in ("baked", "camera"):
                rs = sel(vol, color, mode)
                xs = [r["precompute"]["precompute"] for r in rs if "precompute" in r]
                pre[mode] = statistics.median(xs) if xs else None
                bs = [r["encoding_bytes"] / r["voxels"] for r in rs
                      if r.get("voxels") and "encoding_bytes" in r]
                bpv[mode] = statistics.median(bs) if bs else None
            tabs = [r["table_ms"] for r in sel(vol, color, "camera") if "table_ms" in r]
            t1 = statistics.median([t[0] for t in tabs]) if tabs else None
            t2 = statistics.median([t[1] for t in tabs]) if tabs else None
            f1 = med(vol, color, "camera", "512/1")
            f2 = med(vol, color, "camera", "512/2")
            L.append("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
                vol, color, "%.0f" % pre["baked"] if pre["baked"] else "n/a",
                "%.0f" % pre["camera"] if pre["camera"] else "n/a",
                ratio(pre["camera"], pre["baked"]),
                "%.1f" % bpv["baked"] if bpv["baked"] else "n/a",
                "%.1f" % bpv["camera"] if bpv["camera"] else "n/a",
                "%.3f" % t1 if t1 else "n/a",
                "%.1f%%" % (100 * t1 / f1) if t1 and f1 else "n/a",
                "%.3f" % t2 if t2 else "n/a",
                "%.1f%%" % (100 * t2 / f2) if t2 and f2 else "n/a"))
    L.append("")
    L += lighting_volpack_table(vols, med, a.reps, m, time.time() - started)
    return split_sections(L)


# --- perspective against orthographic ----------------------------------------

def perspective_run(a):
    """The perspective shear-warp frame against the orthographic one: the
    sweep's volumes, transfer functions, 36 views, both threshold settings,
    gray and RGB, one thread, the two projections in one process, their
    frames interleaved in blocks of views (voxwarp_driver --perspective)."""
    vols = a.volumes.split(",")
    if "lung1" in vols and not os.path.exists("samples/lung1_image.nrrd"):
        vols.remove("lung1")  # offline: the other three
    inputs = make_volumes(os.path.join(a.bin, "data"), vols)
    started = time.time()
    records = []
    log = open(os.path.join(a.bin, "perspective.log"), "w")
    for rep in range(a.reps):
        for vol, color, et, mo in each(vols, sizes=False):
            args = inputs[vol] + ["--ramp", VOLUMES[vol]["ramp"], "--gradient-ramp",
                                  VOLUMES[vol]["gramp"], "--up", str(VOLUMES[vol]["up"])] + \
                COMMON + ["--color", color, "--early-termination", str(et), "--min-opacity",
                          str(mo), "--threads", "1", "--no-breakdown", "--perspective",
                          "%g" % a.fov]
            rec = run([os.path.join(a.bin, "voxwarp_driver")] + args, log)
            if "failed" in rec:
                continue
            for md, r in (("persp", rec.pop("persp", {"frames": {}})), ("ortho", rec)):
                r.update(mode=md, volume=vol, color=color, th=(et, mo), rep=rep)
                records.append(r)
            sys.stderr.write("bench: perspective rep %d %-10s %-4s %g/%g %5.1f s\n" %
                             (rep + 1, vol, color, et, mo, rec["wall_s"]))
    log.close()
    m = machine()

    def med(vol, color, th, mode, key, field):
        xs = [x for r in records if (r["volume"], r["color"], r["th"], r["mode"]) ==
              (vol, color, th, mode) for x in r.get(field, {}).get(key, [])]
        return statistics.median(xs) if xs else None

    L = ["## Perspective against orthographic (`scripts/bench.sh --perspective`)", ""]
    L.append("Measured by `scripts/bench.sh --perspective` (%d repetitions, %.0f s) at commit "
             "%s. " % (a.reps, time.time() - started, m["commit"]) + machine_line(m))
    L.append("")
    L.append("The sweep's volumes, transfer functions, 36 views (elevation 20) and both "
             "threshold settings; shear-warp orthographic against `--perspective %g` "
             "(vw_view.fov), one thread. Per-frame time in ms, median over 36 views x %d "
             "repetitions: the process CPU time (`cpu`, less disturbed by other load) and "
             "the ratio perspective / orthographic of it (`x cpu`) and of the wall-clock "
             "medians (`x wall`). The two projections of a row ran in one process, in "
             "blocks of 4 views: each block in one projection, then in the other, the first "
             "alternating, so that a machine whose speed drifts shifts both alike."
             % (a.fov, a.reps))
    L.append("")
    L.append("| volume | color | ET / min | size | ortho cpu | persp cpu | x cpu | x wall |")
    L.append("|---|---|---|---|---|---|---|---|")
    xs = []
    for vol, color, et, mo in each(vols, sizes=False):
        for size in SIZES:
            k = "%d/1" % size
            oc, pc = med(vol, color, (et, mo), "ortho", k, "cpu"), \
                med(vol, color, (et, mo), "persp", k, "cpu")
            ow, pw = med(vol, color, (et, mo), "ortho", k, "frames"), \
                med(vol, color, (et, mo), "persp", k, "frames")
            if oc and pc:
                xs.append(pc / oc)
            L.append("| %s | %s | %g / %g | %d | %s | %s | %s | %s |" % (
                vol, color, et, mo, size, "%.2f" % oc if oc else "n/a",
                "%.2f" % pc if pc else "n/a", ratio(pc, oc), ratio(pw, ow)))
    if xs:
        L.append("")
        L.append("Ratio perspective / orthographic (CPU time): median %.2fx, %.2f-%.2fx over "
                 "the %d rows (goal <= 1.5x)." % (statistics.median(xs), min(xs), max(xs),
                                                  len(xs)))
    L.append("")
    return split_sections(L)


def lighting_volpack_table(vols, med, reps, m, elapsed):
    """The camera mode against VolPack re-shading per frame, rows of the
    lighting run (the same records, measured in the same run)."""
    L = ["## Camera lighting against VolPack re-shading per frame", ""]
    L.append("Measured by `scripts/bench.sh --lighting` (%d repetitions, %.0f s) at commit %s. "
             % (reps, elapsed, m["commit"]) + machine_line(m) + load_note(m["load"]))
    L.append("")
    L.append("The same run as the camera / baked table: for each row VolPack ran right after "
             "voxwarp's two modes, calling vpShadeTable (its table over the 13-bit normal "
             "codes for this view's lights) before every vpRenderClassifiedVolume, timed "
             "with the frame: the same per-frame work as voxwarp's camera mode (one table "
             "per view, one lookup per voxel). VolPack has one thread. Per-frame ms, median "
             "over 36 views x %d repetitions; `cam/VP` = voxwarp camera / VolPack (below 1: "
             "voxwarp is faster), by wall clock and, for one thread, by process CPU time."
             % reps)
    L.append("")
    L.append("| volume | color | size | VolPack | camera 1t | cam/VP 1t | cam/VP cpu | "
             "camera 2t | cam/VP 2t |")
    L.append("|---|---|---|---|---|---|---|---|---|")
    r1, rc, r2 = [], [], []
    for vol in vols:
        for color in COLORS:
            for size in SIZES:
                k1, k2 = "%d/1" % size, "%d/2" % size
                vp, vpc = med(vol, color, "volpack", k1), med(vol, color, "volpack", k1, "cpu")
                c1, c2 = med(vol, color, "camera", k1), med(vol, color, "camera", k2)
                cc = med(vol, color, "camera", k1, "cpu")
                for lst, x, y in ((r1, c1, vp), (rc, cc, vpc), (r2, c2, vp)):
                    if x and y:
                        lst.append(x / y)
                L.append("| %s | %s | %d | %s | %s | %s | %s | %s | %s |" % (
                    vol, color, size, "%.2f" % vp if vp else "n/a",
                    "%.2f" % c1 if c1 else "n/a", ratio(c1, vp), ratio(cc, vpc),
                    "%.2f" % c2 if c2 else "n/a", ratio(c2, vp)))
    if r1:
        L.append("")
        L.append("Camera / VolPack over the rows: one thread median %.2fx (%.2f-%.2fx) by wall "
                 "clock, %s by CPU time; two threads median %.2fx (%.2f-%.2fx)."
                 % (statistics.median(r1), min(r1), max(r1),
                    "median %.2fx (%.2f-%.2fx)" % (statistics.median(rc), min(rc), max(rc))
                    if rc else "n/a",
                    statistics.median(r2) if r2 else 0, min(r2) if r2 else 0,
                    max(r2) if r2 else 0))
    return L


# --- the end-to-end rotate job ---------------------------------------------

ROTATE_INPUT = ["tests/data/ch2.nii.gz", "--preset", "mri-head"]
ROTATE_FRAMES = 360
ROTATE_SIZE = "512x512"


def timed(cmd, stdout=subprocess.DEVNULL):
    """(wall s, CPU s = user + system of the child, stdout text)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.time()
    p = subprocess.run(cmd, stdout=stdout, stderr=subprocess.PIPE, text=True)
    wall = time.time() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode != 0:
        raise SystemExit("run.py: %s failed (%d): %s" % (" ".join(cmd), p.returncode,
                                                         p.stderr.strip()))
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, p.stdout if stdout == subprocess.PIPE else ""


def rotate_run(a):
    """Wall and CPU time of `voxwarp rotate` of ch2, 360 frames at 512x512:
    PNG files (default level 6 and level 1) and a raw stream to /dev/null,
    with the precompute and after it; --reps interleaved repetitions."""
    tool = a.voxwarp
    if not os.access(tool, os.X_OK):
        raise SystemExit("run.py: no %s (make)" % tool)
    frames_dir = os.path.join(a.bin, "rotate")
    base = [tool, "rotate"] + ROTATE_INPUT + ["--size", ROTATE_SIZE, "--quiet"]
    png = os.path.join(frames_dir, "f_%04d.png")
    configs = [
        ("PNG files, `--png-level 6` (default)", base + ["--frames", str(ROTATE_FRAMES),
                                                          "-o", png, "--json"]),
        ("PNG files, `--png-level 1`", base + ["--frames", str(ROTATE_FRAMES), "-o", png,
                                               "--png-level", "1", "--json"]),
        ("raw stream, `--raw -o - > /dev/null`", base + ["--frames", str(ROTATE_FRAMES),
                                                         "-o", "-", "--raw"]),
        ("precompute + 1 frame, raw stream", base + ["--frames", "1", "-o", "-", "--raw"]),
    ]
    load0 = load_average()
    res = {name: [] for name, _ in configs}
    started = time.time()
    for rep in range(a.reps):
        for name, cmd in configs:
            shutil.rmtree(frames_dir, ignore_errors=True)
            js = "--json" in cmd
            wall, cpu, out = timed(cmd, subprocess.PIPE if js else subprocess.DEVNULL)
            rec = dict(wall=wall, cpu=cpu)
            if js:
                j = json.loads(out)
                rec.update(pre=j["precompute_seconds"], after=j["frames_seconds"],
                           timings=j["timings"], rss=j["max_rss_bytes"] / 1048576,
                           enc=j["encoding_bytes"], jobs=j["jobs"])
            res[name].append(rec)
            sys.stderr.write("bench: rotate rep %d %-40s %6.2f s\n" % (rep + 1, name, wall))
    shutil.rmtree(frames_dir, ignore_errors=True)
    m = machine()
    with open(os.path.join(a.bin, "raw-rotate.json"), "w") as f:
        json.dump(dict(machine=m, results=res), f)

    def med(name, key):
        xs = [r[key] for r in res[name] if key in r]
        return statistics.median(xs) if xs else None

    one = configs[3][0]
    pre_wall, pre_cpu = med(one, "wall"), med(one, "cpu")
    raw_name = configs[2][0]
    raw_after = med(raw_name, "wall") - pre_wall
    L = ["## Rotation sequences (`voxwarp rotate`)\n"]
    L.append("The end-to-end job: `voxwarp rotate tests/data/ch2.nii.gz --preset mri-head "
             "--frames %d --size %s --quiet` (ch2 181x217x181, gray), read, classified and "
             "run-length encoded once, then the frames rendered and written, frame-parallel "
             "(`--jobs` default). Measured at commit %s, %d interleaved repetitions "
             "(%.0f s), medians. %s Load average before %s, after %s.%s" %
             (ROTATE_FRAMES, ROTATE_SIZE, m["commit"], a.reps, time.time() - started,
              machine_line(m, load=False), load0, load_average(), load_note(load0)))
    L.append("")
    L.append("Wall = the whole command; CPU = user + system seconds of the process (all "
             "threads). *After the precompute*: the PNG rows' wall time is rotate's own "
             "`frames_seconds` (`--json`), the raw stream's (where `--json` cannot share "
             "stdout) its wall time minus that of the same command with `--frames 1`; CPU "
             "after the precompute subtracts that 1-frame run's CPU time. `vs raw` = the "
             "row's wall time after the precompute / the raw stream's. CPU / wall above 1: "
             "both cores busy.\n")
    L.append("| output | wall s | precompute s | after precompute s | fps | vs raw | CPU s | "
             "CPU after precompute s | CPU / wall | max RSS MB |")
    L.append("|---|---|---|---|---|---|---|---|---|---|")
    for name, cmd in configs[:3]:
        wall, cpu = med(name, "wall"), med(name, "cpu")
        if name == raw_name:
            pre, after, rss = pre_wall, raw_after, None
        else:
            pre, after, rss = med(name, "pre"), med(name, "after"), med(name, "rss")
        L.append("| %s | %.2f | %.2f | %.2f | %.0f | %.2fx | %.2f | %.2f | %.2f | %s |" % (
            name, wall, pre, after, ROTATE_FRAMES / after, after / raw_after, cpu,
            cpu - pre_cpu, cpu / wall, "%.0f" % rss if rss else "n/a"))
    png0 = configs[0][0]
    t = {k: statistics.median([r["timings"][k] for r in res[png0]])
         for k in res[png0][0]["timings"]}
    L.append("")
    L.append("The precompute alone (`--frames 1`, raw stream, whole command including the "
             "one frame): %.2f s wall, %.2f s CPU. Its phases from `--json` (default PNG "
             "row, s): %s (encode 0: the encodings are built in the classify pass); they "
             "hold %.1f MB. `render` and `write` there are the workers' wall times summed "
             "(%d workers on %s cores, so waiting for a core counts): %.2f s and %.2f s.\n" %
             (pre_wall, pre_cpu, ", ".join("%s %.3f" % (k, t[k])
                                         for k in ("load", "prep", "classify", "encode")),
              res[png0][0]["enc"] / 1e6, res[png0][0]["jobs"], m["cores"], t["render"],
              t["write"]))
    return split_sections(L)


# --- scale: volume size and image size -------------------------------------

SCALE_N = [128, 256, 384, 512]
SCALE_SIZES = [256, 512, 1024, 2048]
SCALE_VIEWS = {128: 72, 256: 48, 384: 36, 512: 24}
SCALE_RAMP = "108:0,128:1,148:0"
# The gradient ramp of ml256 (0:0,1:0,4:1 value units per voxel), scaled
# with the voxel size so that every N gets the same transfer function of
# the continuous signal on [-1, 1]^3.
SCALE_GRAMP = (0.0, 1.0, 4.0)


def scale_run(a):
    data_dir = os.path.join(a.bin, "data")
    inputs = make_volumes(data_dir, ["ml%d" % n for n in SCALE_N])
    timev = time_v()
    load0 = load_average()
    started = time.time()
    recs = {}
    log = open(os.path.join(a.bin, "run-scale.log"), "w")
    for n in SCALE_N:
        g = 255.0 / (n - 1)
        gramp = "%g:0,%g:0,%g:1" % tuple(x * g for x in SCALE_GRAMP)
        args = inputs["ml%d" % n] + COMMON + [
            "--ramp", SCALE_RAMP, "--gradient-ramp", gramp, "--up", "2", "--color", "rgb",
            "--sizes", ",".join(map(str, SCALE_SIZES)), "--views", str(SCALE_VIEWS[n])]
        for prog, extra in (("volpack", []), ("voxwarp", ["--threads", "1,2",
                                                          "--no-breakdown"])):
            rec = run(timev + [os.path.join(a.bin, prog + "_driver")] + args + extra, log)
            if "failed" in rec:
                raise SystemExit("run.py: %s on ml%d failed: %s" % (prog, n, rec["failed"]))
            recs[(prog, n)] = rec
            sys.stderr.write("bench: scale ml%d %-7s %5.1f s\n" % (n, prog, rec["wall_s"]))
    log.close()
    m = machine()
    with open(os.path.join(a.bin, "raw-scale.json"), "w") as f:
        json.dump(dict(machine=m, records={"%s/%d" % k: v for k, v in recs.items()}), f)

    def frame(prog, n, size, threads=1, field="frames"):
        xs = recs[(prog, n)].get(field, {}).get("%d/%d" % (size, threads), [])
        return statistics.median(xs) if xs else None

    def rss(prog, n):
        r = recs[(prog, n)]
        return r.get("time_maxrss_kb", r.get("maxrss_kb", 0)) / 1024

    def slope(xs, ys):
        """Exponent k of y ~ x^k: least squares on the logarithms."""
        lx, ly = [math.log(x) for x in xs], [math.log(y) for y in ys]
        mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
        return sum((u - mx) * (v - my) for u, v in zip(lx, ly)) / \
            sum((u - mx) ** 2 for u in lx)

    L = ["## Scale: volume size and image size\n"]
    L.append("`scripts/bench.sh --scale`: the Marschner-Lobb signal of ml256 sampled at "
             "N^3 = %s (8-bit, scripts/bench/mkvol.py), one transfer function of the "
             "signal for all (value ramp %s; gradient ramp %s value units per voxel at "
             "256^3, scaled by 255 / (N - 1) with the voxel size), RGB, thresholds 0.95 / "
             "0.05, the full run's shading and elevation, square images %s. Per-frame times "
             "are medians over the views (%s views for N = %s), ms; one run at commit %s "
             "(%.0f s). %s Load average before %s, after %s.%s\n" %
             (", ".join(map(str, SCALE_N)), SCALE_RAMP,
              "%g:0,%g:0,%g:1" % SCALE_GRAMP, ", ".join("%d^2" % s for s in SCALE_SIZES),
              "/".join(str(SCALE_VIEWS[n]) for n in SCALE_N),
              "/".join(map(str, SCALE_N)), m["commit"], time.time() - started,
              machine_line(m, load=False), load0, load_average(), load_note(load0)))
    L.append("Per volume: the non-transparent voxels (voxwarp's), the bytes of the three "
             "run-length encodings as each library reports them, the precompute "
             "(voxwarp: `vw_rle_classify` on all cores; VolPack: vpVolumeNormals + "
             "vpClassifyVolume) and the peak memory of the driver process (maximum "
             "resident set size from `/usr/bin/time -v`, which includes the driver's own "
             "copy of the 8-bit volume, N^3 bytes, and the largest image).\n")
    L.append("| N | voxels | kept | voxwarp encoding MB | VolPack encoding MB | voxwarp "
             "precompute ms | VolPack precompute ms | voxwarp / VolPack | voxwarp peak MB | "
             "VolPack peak MB |")
    L.append("|---|---|---|---|---|---|---|---|---|---|")
    for n in SCALE_N:
        w, v = recs[("voxwarp", n)], recs[("volpack", n)]
        wp, vp = w["precompute"]["precompute"], v["precompute"]["precompute"]
        L.append("| %d | %.1f M | %.2f M | %.1f | %.1f | %.0f | %.0f | %.2f | %.0f | %.0f |" % (
            n, n ** 3 / 1e6, w["voxels"] / 1e6, w["encoding_bytes"] / 1e6,
            v["encoding_bytes"] / 1e6, wp, vp, wp / vp, rss("voxwarp", n), rss("volpack", n)))
    L.append("")
    L.append("Per frame, ms: wall time, and the process CPU time of the 1-thread frames, "
             "which the other load on the machine disturbs less (the growth exponents "
             "below and the plot use it). `VolPack / voxwarp` = VolPack's median / "
             "voxwarp's on one thread (above 1 voxwarp is faster).\n")
    L.append("| N | image | voxwarp 1t | voxwarp 2t | VolPack | VolPack / voxwarp | voxwarp "
             "1t CPU | VolPack CPU | VolPack / voxwarp by CPU |")
    L.append("|---|---|---|---|---|---|---|---|---|")
    for n in SCALE_N:
        for size in SCALE_SIZES:
            w1, w2, v1 = frame("voxwarp", n, size), frame("voxwarp", n, size, 2), \
                frame("volpack", n, size)
            c1, cv = frame("voxwarp", n, size, 1, "cpu"), frame("volpack", n, size, 1, "cpu")
            L.append("| %d | %d | %.2f | %.2f | %.2f | %s | %.2f | %.2f | %s |" % (
                n, size, w1, w2, v1, ratio(v1, w1), c1, cv, ratio(cv, c1)))
    L.append("")

    # Growth: exponents of the fitted power laws, on CPU times.
    def cpu(prog, n, size):
        return frame(prog, n, size, 1, "cpu")

    def fit_n(prog, size):
        return slope(SCALE_N, [cpu(prog, n, size) for n in SCALE_N])

    def fit_img(prog, n):
        return slope(SCALE_SIZES, [cpu(prog, n, s) for s in SCALE_SIZES])

    def pre(prog, n):
        return recs[(prog, n)]["precompute"]["precompute"]

    kept = [recs[("voxwarp", n)]["voxels"] / n ** 3 for n in SCALE_N]
    L.append("Growth (exponent k of a least-squares fit y ~ x^k over the four sizes, CPU "
             "times): the frame time grows with the volume edge N as N^%s at images %s "
             "(VolPack N^%s), and with the image edge as size^%s for N = %s (VolPack "
             "size^%s): the compositing dominates (it grows more slowly than the N^3 kept "
             "voxels: early ray termination stops at the front layers) until the image has "
             "many more pixels than the volume has voxels across, when the warp's "
             "per-pixel work (size^2) takes over. Precompute ~ N^%.2f (VolPack "
             "N^%.2f; the voxel count is N^3), encoding bytes ~ N^%.2f (the kept share of "
             "the voxels, %s %%, is about the same at every N), peak memory ~ N^%.2f "
             "(VolPack N^%.2f).\n" %
             ("/".join("%.2f" % fit_n("voxwarp", s) for s in SCALE_SIZES),
              "/".join(map(str, SCALE_SIZES)),
              "/".join("%.2f" % fit_n("volpack", s) for s in SCALE_SIZES),
              "/".join("%.2f" % fit_img("voxwarp", n) for n in SCALE_N),
              "/".join(map(str, SCALE_N)),
              "/".join("%.2f" % fit_img("volpack", n) for n in SCALE_N),
              slope(SCALE_N, [pre("voxwarp", n) for n in SCALE_N]),
              slope(SCALE_N, [pre("volpack", n) for n in SCALE_N]),
              slope(SCALE_N, [recs[("voxwarp", n)]["encoding_bytes"] for n in SCALE_N]),
              "-".join(sorted({"%.1f" % (100 * k) for k in (min(kept), max(kept))})),
              slope(SCALE_N, [rss("voxwarp", n) for n in SCALE_N]),
              slope(SCALE_N, [rss("volpack", n) for n in SCALE_N])))
    svg = os.path.join(os.path.dirname(a.out) or ".", "scale.svg")
    write_scale_svg(svg, recs, lambda prog, n, size: cpu(prog, n, size), rss)
    L.append("Plot: [scale.svg](scale.svg), drawn by scripts/bench/run.py itself (log-log "
             "axes): the 1-thread frame CPU time against N per image size and against the image size per N "
             "(voxwarp 1 thread, solid; VolPack, dashed), precompute and peak memory "
             "against N.\n")
    return split_sections(L)


def write_scale_svg(path, recs, frame, rss):
    """Three log-log panels, plain SVG (no plotting library needed)."""
    colors = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd"]
    panels = []
    panels.append(("frame CPU time, ms, against N (volume N^3)", SCALE_N,
                   [("%d^2" % s, [frame("voxwarp", n, s) for n in SCALE_N], colors[i], False)
                    for i, s in enumerate(SCALE_SIZES)] +
                   [("", [frame("volpack", n, s) for n in SCALE_N], colors[i], True)
                    for i, s in enumerate(SCALE_SIZES)]))
    panels.append(("frame CPU time, ms, against image size", SCALE_SIZES,
                   [("N=%d" % n, [frame("voxwarp", n, s) for s in SCALE_SIZES], colors[i],
                     False) for i, n in enumerate(SCALE_N)] +
                   [("", [frame("volpack", n, s) for s in SCALE_SIZES], colors[i], True)
                    for i, n in enumerate(SCALE_N)]))
    panels.append(("precompute ms, peak MB, against N", SCALE_N,
                   [("precompute", [recs[("voxwarp", n)]["precompute"]["precompute"]
                                    for n in SCALE_N], colors[0], False),
                    ("", [recs[("volpack", n)]["precompute"]["precompute"]
                          for n in SCALE_N], colors[0], True),
                    ("peak MB", [rss("voxwarp", n) for n in SCALE_N], colors[1], False),
                    ("", [rss("volpack", n) for n in SCALE_N], colors[1], True)]))
    pw, ph, ml, mt, mb = 330, 260, 48, 28, 36
    out = ['<svg xmlns="http://www.w3.org/2000/svg" width="%d" height="%d" '
           'font-family="sans-serif" font-size="10">' % (pw * len(panels), ph + 14),
           '<rect width="100%" height="100%" fill="white"/>']
    for k, (title, xs, series) in enumerate(panels):
        x0, x1, y0, y1 = k * pw + ml, (k + 1) * pw - 12, mt, ph - mb
        ys = [y for _, s, _, _ in series for y in s if y]
        lx = (math.log10(min(xs)), math.log10(max(xs)))
        ly = (math.floor(math.log10(min(ys))), math.ceil(math.log10(max(ys))))

        def px(x):
            return x0 + (math.log10(x) - lx[0]) / (lx[1] - lx[0]) * (x1 - x0)

        def py(y):
            return y1 - (math.log10(y) - ly[0]) / (ly[1] - ly[0]) * (y1 - y0)

        out.append('<text x="%d" y="16">%s</text>' % (x0, title))
        out.append('<rect x="%d" y="%d" width="%d" height="%d" fill="none" stroke="#888"/>'
                   % (x0, y0, x1 - x0, y1 - y0))
        for x in xs:
            out.append('<line x1="%.1f" y1="%d" x2="%.1f" y2="%d" stroke="#ddd"/>'
                       '<text x="%.1f" y="%d" text-anchor="middle">%d</text>' %
                       (px(x), y0, px(x), y1, px(x), y1 + 12, x))
        for e in range(int(ly[0]), int(ly[1]) + 1):
            for mant in (1, 2, 5):
                y = mant * 10.0 ** e
                if y > 10.0 ** ly[1] * 1.0001:
                    break
                out.append('<line x1="%d" y1="%.1f" x2="%d" y2="%.1f" stroke="#eee"/>' %
                           (x0, py(y), x1, py(y)))
                out.append('<text x="%d" y="%.1f" text-anchor="end">%g</text>' %
                           (x0 - 3, py(y) + 3, y))
        legend = 0
        for label, s, color, dashed in series:
            pts = " ".join("%.1f,%.1f" % (px(x), py(y)) for x, y in zip(xs, s) if y)
            out.append('<polyline points="%s" fill="none" stroke="%s" stroke-width="1.5"%s/>'
                       % (pts, color, ' stroke-dasharray="4,3"' if dashed else ""))
            if label:
                out.append('<text x="%d" y="%d" fill="%s">%s</text>' %
                           (x0 + 6, y0 + 12 + 12 * legend, color, label))
                legend += 1
    out.append('<text x="%d" y="%d">solid: voxwarp (1 thread), dashed: VolPack; log-log '
               'axes; scripts/bench.sh --scale</text>' % (ml, ph + 8))
    out.append("</svg>")
    with open(path + ".tmp", "w") as f:
        f.write("\n".join(out) + "\n")
    os.replace(path + ".tmp", path)


def each(vols, sizes=True):
    """(volume, color, early termination, min opacity[, size]) in table order."""
    for vol in vols:
        for color in COLORS:
            for et, mo in THRESHOLDS:
                if not sizes:
                    yield vol, color, et, mo
                    continue
                for size in SIZES:
                    yield vol, color, et, mo, size


def pooled(records, prog, vol, color, et, mo, key, field="frames"):
    xs = []
    for r in records:
        if r["program"] == prog and r["volume"] == vol and r["color"] == color and \
                (prog == "vtk" or (r["et"], r["mo"]) == (et, mo)):
            xs += r.get(field, {}).get(key, [])
    return stats(xs)


def pick(records, prog, vol, color=None, et=None, mo=None):
    return [r for r in records if r["program"] == prog and r["volume"] == vol and
            (color is None or r["color"] == color) and
            (et is None or prog == "vtk" or (r["et"], r["mo"]) == (et, mo))]


def write_markdown(records, vols, m, reps, vtk_reps, elapsed, failures):
    has_vtk = any(r["program"] == "vtk" for r in records)
    L = [TITLE + "\n"]
    L.append("Measured by `scripts/bench.sh` (%d repetitions, %.0f s) at commit %s." %
             (reps, elapsed, m["commit"]))
    L.append(machine_line(m) + "\n")
    L.append("Same 8-bit volume for all programs, opacity = value ramp x gradient-magnitude "
             "ramp, Phong shading with one white directional light (fixed to the volume), "
             "36 views 10 degrees apart at elevation 20, zoom 1 (the bounding sphere fills "
             "the image), one intermediate-image pixel per voxel for both shear-warp programs "
             "(voxwarp's automatic supersampling of thick slices is off: lung1's side views "
             "would otherwise get 9 rows per slice). Times are per frame in ms: median (min-max) over 36 views x %d "
             "repetitions. `speedup` = the other program's median / voxwarp's median "
             "(above 1: voxwarp is faster). VolPack is single-threaded; VTK "
             "(vtkFixedPointVolumeRayCastMapper) runs 2 threads, %d repetition(s), and has "
             "no settable thresholds (its row repeats under both threshold settings).\n" %
             (reps, vtk_reps))
    if failures:
        L.append("**Runs that failed** (left out of the tables):\n")
        L += ["- " + f for f in failures]
        L.append("")
    L.append("## Per-frame render time\n")
    hdr = "| volume | color | ET / min | size | VolPack 1t | voxwarp 1t | voxwarp 2t |"
    sep = "|---|---|---|---|---|---|---|"
    if has_vtk:
        hdr += " VTK 2t |"
        sep += "---|"
    hdr += " speedup vs VolPack 1t / 2t |"
    sep += "---|"
    if has_vtk:
        hdr += " speedup vs VTK (2t) |"
        sep += "---|"
    L += [hdr, sep]
    speed, cpu1 = {}, {}
    for vol, color, et, mo, size in each(vols):
        vp = pooled(records, "volpack", vol, color, et, mo, "%d/1" % size)
        w1 = pooled(records, "voxwarp", vol, color, et, mo, "%d/1" % size)
        w2 = pooled(records, "voxwarp", vol, color, et, mo, "%d/2" % size)
        vt = pooled(records, "vtk", vol, color, et, mo, "%d/2" % size)
        row = "| %s | %s | %g / %g | %d | %s | %s | %s |" % (
            vol, color, et, mo, size, fmt_ms(vp), fmt_ms(w1), fmt_ms(w2))
        if has_vtk:
            row += " %s |" % fmt_ms(vt)
        s1 = vp[0] / w1[0] if vp and w1 else None
        s2 = vp[0] / w2[0] if vp and w2 else None
        row += " %s / %s |" % (ratio(vp and vp[0], w1 and w1[0]),
                               ratio(vp and vp[0], w2 and w2[0]))
        if has_vtk:
            row += " %s |" % ratio(vt and vt[0], w2 and w2[0])
        L.append(row)
        speed[(vol, color, et, mo, size)] = (vp, s1, s2)
    L.append("")

    L.append("## One thread by CPU time\n")
    L.append("The process CPU time of each 1-thread frame (median, ms): on a shared machine "
             "it is disturbed less by other load than the wall time above (preemption does "
             "not count; cache and memory-bandwidth sharing still do). `voxwarp 2t CPU` is "
             "the CPU time summed over both threads: the work of a 2-thread frame.\n")
    L.append("| volume | color | ET / min | size | VolPack | voxwarp 1t | speedup 1t | "
             "voxwarp 2t CPU |")
    L.append("|---|---|---|---|---|---|---|---|")
    for vol, color, et, mo, size in each(vols):
        vp = pooled(records, "volpack", vol, color, et, mo, "%d/1" % size, "cpu")
        w1 = pooled(records, "voxwarp", vol, color, et, mo, "%d/1" % size, "cpu")
        w2 = pooled(records, "voxwarp", vol, color, et, mo, "%d/2" % size, "cpu")
        if not vp or not w1:
            continue
        L.append("| %s | %s | %g / %g | %d | %.2f | %.2f | %s | %s |" % (
            vol, color, et, mo, size, vp[0], w1[0], ratio(vp[0], w1[0]),
            "%.2f" % w2[0] if w2 else "n/a"))
        cpu1[(vol, color, et, mo, size)] = vp[0] / w1[0]
    L.append("")

    L.append("## Precompute (once per volume and transfer function)\n")
    L.append("VolPack: vpVolumeNormals + vpClassifyVolume (+ vpShadeTable, under 1 ms). "
             "voxwarp (all cores): total = vw_rle_classify, what render and rotate run "
             "(window, gradient, equation 2, the lookup table of section 5.1 and the three "
             "run-length encodings, which vpClassifyVolume also builds, in one pass over "
             "z-slabs); the breakdown columns time the two-step path on the same volume: "
             "classify = vw_classify_volume (the dense classified volume), rle = vw_rle_build "
             "of it. Median over %d repetitions, ms. Goal: voxwarp <= 1/3 of "
             "VolPack.\n" % reps)
    L.append("| volume | color | min opacity | VolPack normals | VolPack classify | VolPack "
             "total | voxwarp classify | rle | voxwarp total | voxwarp / "
             "VolPack |" + (" VTK first Render() |" if has_vtk else ""))
    L.append("|---|---|---|---|---|---|---|---|---|---|" + ("---|" if has_vtk else ""))
    pre = {}

    def med(rs, part):
        return statistics.median([r["precompute"][part] for r in rs])

    for vol, color, et, mo in each(vols, sizes=False):
        vp = pick(records, "volpack", vol, color, et, mo)
        vw = pick(records, "voxwarp", vol, color, et, mo)
        if not vp or not vw:
            continue
        vtot = med(vp, "normals") + med(vp, "classify")
        wt = med(vw, "precompute")
        row = "| %s | %s | %g | %.0f | %.0f | %.0f | %s | %.0f | %.2f |" % (
            vol, color, mo, med(vp, "normals"), med(vp, "classify"), vtot,
            " | ".join("%.0f" % med(vw, k) for k in ("classify", "rle")),
            wt, wt / vtot)
        if has_vtk:
            vt = pick(records, "vtk", vol, color)
            row += " %s |" % ("%.0f" % med(vt, "precompute") if vt else "n/a")
        L.append(row)
        pre[(vol, color, mo)] = wt / vtot
    L.append("")

    L.append("## Same work, same picture\n")
    L.append("Non-transparent voxels each program keeps (opacity above the minimum), the "
             "bytes of the three run-length encodings, and the PSNR of voxwarp's image "
             "against VolPack's for view %d (azimuth %d degrees; they differ because "
             "VolPack quantizes normals to 13 bits and shades by table; lung1 also because "
             "VolPack's gradient ignores the 5 mm slice spacing).\n" %
             (SAVE_VIEW, SAVE_VIEW * 10))
    L.append("| volume | color | ET / min | VolPack voxels | voxwarp voxels | VolPack "
             "encoding MB | voxwarp encoding MB | PSNR 256 | PSNR 512 |")
    L.append("|---|---|---|---|---|---|---|---|---|")
    for vol, color, et, mo in each(vols, sizes=False):
        vp = pick(records, "volpack", vol, color, et, mo)
        vw = pick(records, "voxwarp", vol, color, et, mo)
        if not vp or not vw:
            continue
        ps = vw[0]["psnr"]
        L.append("| %s | %s | %g / %g | %d | %d | %.1f | %.1f | %s | %s |" % (
            vol, color, et, mo, vp[0]["voxels"], vw[0]["voxels"],
            vp[0]["encoding_bytes"] / 1e6, vw[0]["encoding_bytes"] / 1e6,
            "%.1f dB" % ps["256"] if "256" in ps else "n/a",
            "%.1f dB" % ps["512"] if "512" in ps else "n/a"))
    L.append("")

    L.append("## Peak memory (maximum resident set size, MB)\n")
    L.append("From `/usr/bin/time -v` (the drivers' own getrusage where it is missing); "
             "largest over runs. VTK's includes the Python interpreter and the VTK "
             "libraries.\n")
    L.append("| volume | what | VolPack | voxwarp |" + (" VTK |" if has_vtk else ""))
    L.append("|---|---|---|---|" + ("---|" if has_vtk else ""))
    for vol in vols:
        def peak(prog):
            rs = pick(records, prog, vol)
            if not rs:
                return "n/a"
            return "%.0f" % (max(r.get("time_maxrss_kb", r.get("maxrss_kb", 0))
                                 for r in rs) / 1024)
        row = "| %s | %s | %s | %s |" % (vol, VOLUMES[vol]["desc"], peak("volpack"),
                                         peak("voxwarp"))
        if has_vtk:
            row += " %s |" % peak("vtk")
        L.append(row)
    L.append("")

    L.append("## Goals\n")
    L.append("Rendering: RGB 512x512, voxwarp 1 thread >= 1x VolPack (aim 3x), 2 threads "
             ">= 1.8x, on brainsmall, ch2 and the 256^3 Marschner-Lobb phantom.\n")
    L.append("| volume | ET / min | VolPack ms | voxwarp 1t speedup | (by CPU time) | "
             "voxwarp 2t speedup | met |")
    L.append("|---|---|---|---|---|---|---|")
    for vol in [v for v in ("brainsmall", "ch2", "ml256") if v in vols]:
        for et, mo in THRESHOLDS:
            vp, s1, s2 = speed.get((vol, "rgb", et, mo, 512), (None, None, None))
            if not vp or s1 is None:
                continue
            ok = s1 >= 1.0 and s2 >= 1.8
            c1 = cpu1.get((vol, "rgb", et, mo, 512))
            L.append("| %s | %g / %g | %.2f | %.2fx | %s | %.2fx | %s |" % (
                vol, et, mo, vp[0], s1, "%.2fx" % c1 if c1 else "n/a", s2,
                "yes" if ok else "**no**"))
    L.append("")
    L.append("Precompute: voxwarp <= 1/3 of VolPack (ch2 and the 256^3 phantom "
             "named; all shown).\n")
    L.append("| volume | color | min opacity | voxwarp / VolPack | met |")
    L.append("|---|---|---|---|---|")
    for (vol, color, mo), r in pre.items():
        L.append("| %s | %s | %g | %.2f | %s |" % (vol, color, mo, r,
                                                    "yes" if r <= 1 / 3 else "**no**"))
    L.append("")
    slower = ["%s %s %d ET %g/%g (%.2fx)" % (k[0], k[1], k[4], k[2], k[3], v[1])
              for k, v in speed.items() if v[1] is not None and v[1] < 1.0]
    L.append("Configurations where voxwarp on 1 thread is slower than VolPack: %d of %d%s\n"
             % (len(slower), len(speed), (": " + "; ".join(slower)) if slower else "."))
    L.append("Images of the compared view: build/bench/images/ after a run "
             "(volpack_*.png, voxwarp_*.png, vtk_*.png).")
    return L


if __name__ == "__main__":
    main()
