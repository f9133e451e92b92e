#!/usr/bin/env python3
"""run.py - the full side-by-side benchmark (called by scripts/bench.sh).

Every configuration (volume x gray/RGB x thresholds) is measured by each
program in turn (VolPack, voxwarp, VTK, then the next configuration), and
the whole sweep is repeated --reps times, so that machine drift hits every
program alike.  Each program run precomputes once and renders the 36 views
at 256x256 and 512x512 (voxwarp with 1 and 2 threads); the frame times of
all repetitions are pooled.  Writes bench/results.md (Markdown) and the raw
records to build/bench/raw.json.  Standard library only."""

import argparse
import datetime
import json
import os
import platform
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
    rec = {"frames": {}, "psnr": {}}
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
                load=open("/proc/loadavg").read().split()[0] if os.path.exists("/proc/loadavg")
                else "?")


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
    ap.add_argument("--vtk-run", default="")
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--vtk-reps", type=int, default=1,
                    help="repetitions that include VTK (it takes most of the time)")
    ap.add_argument("--volumes", default="brainsmall,ch2,lung1,ml256")
    ap.add_argument("--no-vtk", action="store_true")
    ap.add_argument("--out", default="bench/results.md")
    a = ap.parse_args()
    os.chdir(a.root)
    vols = a.volumes.split(",")
    data_dir = os.path.join(a.bin, "data")
    img_dir = os.path.join(a.bin, "images")
    os.makedirs(img_dir, exist_ok=True)
    started = time.time()

    p = subprocess.run([sys.executable, "scripts/bench/mkvol.py", data_dir] + vols,
                       stdout=subprocess.PIPE, text=True)
    if p.returncode != 0:
        raise SystemExit("run.py: the input volumes could not be made (see above)")
    inputs = {}
    for line in p.stdout.splitlines():
        name, path, dim, spacing = line.split()
        inputs[name] = ["--input", path, "--dim", dim, "--spacing", spacing,
                        "--ramp", VOLUMES[name]["ramp"], "--gradient-ramp",
                        VOLUMES[name]["gramp"], "--up", str(VOLUMES[name]["up"])]

    timev = ["/usr/bin/time", "-v"] if os.access("/usr/bin/time", os.X_OK) else []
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
    write_markdown(a.out, records, vols, m, a.reps, min(a.reps, a.vtk_reps), elapsed, failures)
    sys.stderr.write("bench: wrote %s (%.0f s)\n" % (a.out, elapsed))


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


def write_markdown(path, records, vols, m, reps, vtk_reps, elapsed, failures):
    has_vtk = any(r["program"] == "vtk" for r in records)
    L = []
    L.append("# voxwarp vs VolPack vs VTK: side-by-side benchmark\n")
    L.append("Measured %s UTC by `scripts/bench.sh` (%d repetitions, %.0f s), commit %s." %
             (datetime.datetime.utcnow().strftime("%Y-%m-%d %H:%M"), reps, elapsed, m["commit"]))
    L.append("Machine: %s, %s cores, %s RAM, Linux %s, %s; VolPack %s, VTK %s "
             "(python3-vtk9); load average at the end %s.\n" %
             (m["cpu"], m["cores"], m["memory"], m["kernel"], m["cc"], m["volpack"], m["vtk"],
              m["load"]))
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
             "of it. Median over %d repetitions, ms. Target (issue 3): voxwarp <= 1/3 of "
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

    L.append("## Targets\n")
    L.append("Issue 5: RGB 512x512, voxwarp 1 thread >= 1x VolPack (aim 3x), 2 threads "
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
    L.append("Issue 3: precompute voxwarp <= 1/3 of VolPack (ch2 and the 256^3 phantom "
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
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    with open(path + ".tmp", "w") as f:
        f.write("\n".join(L) + "\n")
    os.replace(path + ".tmp", path)


if __name__ == "__main__":
    main()
