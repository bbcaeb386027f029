#!/usr/bin/env python3
"""The experiments of Bethel et al. 2003 (reference: ../shared/reference), on Tessera.

Runs tessera-volren (scenegraph/apps) with R ranks on walls of N crservers through crlaunch,
each server's chain `perf, render`, and reads from every server's perf rows how many bytes
of 3D textures (counter texture.bytes.image.3d) it received in each frame. Writes to --out:

  traffic.csv   one line per run, server and frame: the bytes that server received
  runs.csv      one line per run: totals, the first frame against the source, the busiest
                server, the last frame with texture traffic
  plots/*.svg   the paper's figures 6, 7, 8, 9, 12, 13, 15 as far as our runs make them
  table.md      our figures beside the paper's
  images/       each run's last wall image

The experiments (as in the paper):
  ranks    6 servers, 1..32 ranks: the traffic does not depend on the ranks (figure 6)
  servers  6 ranks on 4, 6, 9, 24 servers: per frame in total (7), per server (8), the
           busiest server (9), the first frame's duplication (15)
  lod      the same with --lod (12, 13, 14)

  bench/paper/paper.py [--quick] [--matrix] [--out DIR] [--build DIR] [--ranks 1,2,..]
                       [--servers 4,6,..] [--dims X,Y,Z] [--block N] [--frames N] [--size WxH]
                       [--render egl|null]
--matrix adds every other servers x ranks pair (24 runs in all, about 15 minutes here).
--quick is the small run the tests make (64x32x32 field, 4 servers, 1 and 2 ranks, 4 frames).
Numbers are bytes counted by perf, never timings, so they do not depend on the machine's load.
"""

import argparse
import csv
import importlib.util
import json
import os
import shutil
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
MIB = 1 << 20

# What the paper reports (section 5), for table.md. MB in the paper are MiB: its 160 MB
# source is 640*256*256*4 bytes.
PAPER = {
    "source": "160 MB",
    "first_frame_6": "250 MB",
    "dup": {4: "about 1.4", 6: "about 1.56 (250/160)", 9: "above the trend (a worst-case block-to-tile mapping)", 24: "about 1.8"},
    "last_frame_6": "about 15",
    "busiest_first_6": "about 60 MB (Server-1)",
    "busiest_later_6": "about 20 MB, near frame 4",
    "ranks": "the same for every number of ranks (figure 6)",
    "lod_first": "a dramatic reduction in the first frame",
    "lod_total": "slightly more than full resolution over the whole run",
}

GRIDS = {1: (1, 1), 2: (2, 1), 4: (2, 2), 6: (3, 2), 8: (4, 2), 9: (3, 3), 12: (4, 3), 16: (4, 4),
         24: (6, 4)}


class BenchError(Exception):
    pass


def load_crperf():
    spec = importlib.util.spec_from_file_location("crperf", os.path.join(ROOT, "tools/crperf/crperf.py"))
    m = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(m)
    return m


def int_list(text, what):
    try:
        v = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise BenchError("%s '%s': a comma-separated list of numbers" % (what, text))
    if not v or min(v) < 1:
        raise BenchError("%s '%s': numbers of 1 or more" % (what, text))
    return v


def grid(n):
    if n in GRIDS:
        return GRIDS[n]
    c = max(d for d in range(1, n + 1) if n % d == 0 and d * d <= n)
    return (n // c, c)


def config_text(servers, ranks, width, height, render):
    cols, rows = grid(servers)
    tw, th = width // cols, height // rows
    terminal = '{ spu = "render", backend = "egl" }' if render == "egl" else '{ spu = "null" }'
    out = ["# Written by bench/paper/paper.py: %d servers (%dx%d tiles of %dx%d), %d ranks."
           % (servers, cols, rows, tw, th, ranks), "server = ["]
    for s in range(servers):
        out.append('  { name = "s%d", port = 0, deadlock_timeout = 120, chain = [\n'
                   '    { spu = "perf", file = "${OUT}/perf-${SERVER}.jsonl", token = "paper" },\n'
                   '    %s,\n  ] },' % (s, terminal))
    out += ["]", "", "[mural]", "width = %d" % (tw * cols), "height = %d" % (th * rows), "tiles = ["]
    for s in range(servers):
        out.append('  { server = "s%d", x = %d, y = %d, width = %d, height = %d },'
                   % (s, (s % cols) * tw, (s // cols) * th, tw, th))
    out += ["]", "", "[application]", "processes = %d" % ranks,
            'chain = [{ spu = "tilesort", bucket = "test_all_tiles", swap = "sync" }]', ""]
    return "\n".join(out)


class Xvfb:
    """A private X server for the ranks' windows, unless DISPLAY is set."""

    def __init__(self):
        self.proc = None

    def __enter__(self):
        if os.environ.get("DISPLAY"):
            return self
        r, w = os.pipe()
        self.proc = subprocess.Popen(
            ["Xvfb", "-displayfd", str(w), "-screen", "0", "1280x1024x24", "+extension", "GLX",
             "-nolisten", "tcp", "-noreset"], pass_fds=(w,), stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL)
        os.close(w)
        with os.fdopen(r) as f:
            n = f.readline().strip()
        if not n:
            raise BenchError("Xvfb did not start")
        os.environ["DISPLAY"] = ":" + n
        return self

    def __exit__(self, *exc):
        if self.proc:
            self.proc.terminate()
            self.proc.wait()
            del os.environ["DISPLAY"]


def run_one(a, servers, ranks, lod, work):
    name = "s%d-r%d%s" % (servers, ranks, "-lod" if lod else "")
    out = os.path.join(work, name)
    shutil.rmtree(out, ignore_errors=True)
    os.makedirs(out)
    conf = os.path.join(out, "wall.toml")
    w, h = a.size
    with open(conf, "w") as f:
        f.write(config_text(servers, ranks, w, h, a.render))
    cmd = [os.path.join(a.build, "bin/crlaunch"), conf, "--out", out, "--",
           os.path.join(a.build, "bin/tessera-volren"), "--dims", a.dims, "--block", str(a.block),
           "--frames", str(a.frames), "--size", "%dx%d" % (w, h)]
    if lod:
        cmd.append("--lod")
    t0 = time.monotonic()
    with open(os.path.join(out, "crlaunch.log"), "w") as log:
        rc = subprocess.call(cmd, stdout=log, stderr=subprocess.STDOUT, timeout=a.timeout)
    seconds = time.monotonic() - t0
    if rc != 0:
        with open(os.path.join(out, "crlaunch.log")) as f:
            tail = f.read()[-2000:]
        raise BenchError("%s: crlaunch exited with %d:\n%s" % (name, rc, tail))
    per_server = {}
    for s in range(servers):
        path = os.path.join(out, "perf-s%d.jsonl" % s)
        frames = {}
        with open(path) as f:
            for line in f:
                r = json.loads(line)
                if r.get("trigger") != "swap":
                    continue
                frames[r["frame"]] = frames.get(r["frame"], 0) + r["counters"].get("texture.bytes.image.3d", 0)
        if sorted(frames) != list(range(a.frames)):
            raise BenchError("%s: server s%d has rows for frames %s, expected 0..%d (one combined "
                             "swap per frame)" % (name, s, sorted(frames), a.frames - 1))
        per_server[s] = frames
    image = os.path.join(out, "wall.png")
    if os.path.exists(image):
        os.makedirs(os.path.join(a.out, "images"), exist_ok=True)
        shutil.copy(image, os.path.join(a.out, "images", name + ".png"))
    print("  %-14s %5.1f s" % (name, seconds), flush=True)
    return {"name": name, "servers": servers, "ranks": ranks, "lod": lod, "per_server": per_server}


def summarize(run, source):
    frames = sorted(next(iter(run["per_server"].values())))
    total = {f: sum(s[f] for s in run["per_server"].values()) for f in frames}
    busiest = max(((s, f, v[f]) for s, v in run["per_server"].items() for f in frames), key=lambda t: t[2])
    later = [(s, f, v[f]) for s, v in run["per_server"].items() for f in frames if f > 0]
    busiest_later = max(later, key=lambda t: t[2]) if later else (0, 0, 0)
    moving = [f for f in frames if total[f] > 0]
    run.update({
        "total": total,
        "first": total[frames[0]],
        "all": sum(total.values()),
        "dup": total[frames[0]] / source if source else 0,
        "last_traffic_frame": moving[-1] if moving else -1,
        "busiest_first": max(v[frames[0]] for v in run["per_server"].values()),
        "busiest": busiest,
        "busiest_later": busiest_later,
    })
    return run


def mib(v):
    return "%.1f MiB" % (v / MIB)


def write_outputs(a, runs, source, blocks):
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "traffic.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["run", "servers", "ranks", "lod", "server", "frame", "texture_3d_bytes"])
        for r in runs:
            for s, frames in sorted(r["per_server"].items()):
                for fr, v in sorted(frames.items()):
                    w.writerow([r["name"], r["servers"], r["ranks"], int(r["lod"]), "s%d" % s, fr, v])
    with open(os.path.join(a.out, "runs.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["run", "servers", "ranks", "lod", "source_bytes", "first_frame_bytes",
                    "duplication", "all_frames_bytes", "last_frame_with_traffic",
                    "busiest_first_frame_bytes", "busiest_later_server", "busiest_later_frame",
                    "busiest_later_bytes"])
        for r in runs:
            s, fr, v = r["busiest_later"]
            w.writerow([r["name"], r["servers"], r["ranks"], int(r["lod"]), source, r["first"],
                        "%.4f" % r["dup"], r["all"], r["last_traffic_frame"], r["busiest_first"],
                        "s%d" % s, fr, v])

    crperf = load_crperf()
    plots = os.path.join(a.out, "plots")
    os.makedirs(plots, exist_ok=True)

    def plot(title, series, file):
        crperf.svg_plot(title, [(n, {f: v / MIB for f, v in s.items()}) for n, s in series],
                        os.path.join(plots, file))

    full = [r for r in runs if not r["lod"]]
    lod = [r for r in runs if r["lod"]]
    by_ranks = sorted((r for r in full if r["servers"] == a.main_servers), key=lambda r: r["ranks"])
    by_servers = sorted((r for r in full if r["ranks"] == a.main_ranks), key=lambda r: r["servers"])
    if by_ranks:
        plot("3D texture MiB into all %d servers per frame, by ranks (fig. 6)" % a.main_servers,
             [("%d ranks" % r["ranks"], r["total"]) for r in by_ranks], "fig6-ranks.svg")
    if by_servers:
        plot("3D texture MiB into all servers per frame, %d ranks (fig. 7)" % a.main_ranks,
             [("%d servers" % r["servers"], r["total"]) for r in by_servers], "fig7-servers.svg")
        plot("busiest server's 3D texture MiB per frame (fig. 9)",
             [("%d servers" % r["servers"],
               {f: max(v[f] for v in r["per_server"].values()) for f in r["total"]}) for r in by_servers],
             "fig9-busiest.svg")
    main = next((r for r in by_servers if r["servers"] == a.main_servers), by_ranks[0] if by_ranks else None)
    if main:
        plot("3D texture MiB into each of %d servers per frame, %d ranks (fig. 8)"
             % (main["servers"], main["ranks"]),
             [("s%d" % s, v) for s, v in sorted(main["per_server"].items())], "fig8-per-server.svg")
    if lod:
        plot("3D texture MiB into all servers per frame with LOD (fig. 12)",
             [("%d servers" % r["servers"], r["total"]) for r in sorted(lod, key=lambda r: r["servers"])],
             "fig12-lod.svg")
        pair = [(r, next((f for f in full if f["servers"] == r["servers"] and f["ranks"] == r["ranks"]), None))
                for r in lod]
        for r, f in pair:
            if f and r["servers"] == a.main_servers:
                plot("LOD against full resolution, %d servers (fig. 13)" % r["servers"],
                     [("full", f["total"]), ("LOD", r["total"])], "fig13-lod-vs-full.svg")

    # table.md
    t = ["# The 2003 paper's measurements on Tessera", "",
         "Written by `bench/paper/paper.py%s` (%s)." % (" --quick" if a.quick else "", time.strftime("%Y-%m-%d")),
         "Field %s in blocks of %d^3 (%d blocks), %d frames turning 360 degrees about Y, mural %dx%d, "
         "servers' chains `perf, %s`. Source: %s of RGBA8 3D textures." %
         (a.dims, a.block, blocks, a.frames, a.size[0], a.size[1],
          "render (egl)" if a.render == "egl" else "null", mib(source)), "",
         "Bytes are perf's `texture.bytes.image.3d` counted on each server, per frame (the frame "
         "of the combined swap that ended it). They do not depend on timing.", "",
         "## Beside the paper", "", "| figure | the paper | Tessera |", "|---|---|---|"]
    if main:
        t.append("| first frame, 3D texture bytes into all %d servers (%d ranks) | %s from %s | %s from %s (%.2fx) |"
                 % (main["servers"], main["ranks"], PAPER["first_frame_6"], PAPER["source"],
                    mib(main["first"]), mib(source), main["dup"]))
        t.append("| last frame with texture traffic, %d servers | %s | %d (of 0..%d) |"
                 % (main["servers"], PAPER["last_frame_6"], main["last_traffic_frame"], a.frames - 1))
        s, fr, v = main["busiest_later"]
        t.append("| busiest server, first frame, %d servers | %s | %s |" % (main["servers"], PAPER["busiest_first_6"], mib(main["busiest_first"])))
        t.append("| busiest server after the first frame, %d servers | %s | %s (s%d, frame %d) |"
                 % (main["servers"], PAPER["busiest_later_6"], mib(v), s, fr))
    for r in by_servers:
        t.append("| first-frame duplication, %d servers | %s | %.2f |"
                 % (r["servers"], PAPER["dup"].get(r["servers"], "-"), r["dup"]))
    for n in sorted({r["servers"] for r in full}):
        series = sorted((r for r in full if r["servers"] == n), key=lambda r: r["ranks"])
        if len(series) < 2:
            continue
        spread = {f: max(r["total"][f] for r in series) - min(r["total"][f] for r in series)
                  for f in series[0]["total"]}
        t.append("| traffic per frame against ranks (%s ranks, %d servers) | %s | %s |"
                 % (",".join(str(r["ranks"]) for r in series), n, PAPER["ranks"],
                    "identical in every frame" if not any(spread.values())
                    else "differs by up to %s in a frame" % mib(max(spread.values()))))
    for r in lod:
        f = next((x for x in full if x["servers"] == r["servers"] and x["ranks"] == r["ranks"]), None)
        if not f:
            continue
        t.append("| LOD, first frame, %d servers | %s | %s against %s full |"
                 % (r["servers"], PAPER["lod_first"], mib(r["first"]), mib(f["first"])))
        t.append("| LOD, all frames, %d servers | %s | %s against %s full |"
                 % (r["servers"], PAPER["lod_total"], mib(r["all"]), mib(f["all"])))
    t += ["", "## Every run", "",
          "| run | servers | ranks | LOD | first frame | duplication | all frames | last frame with traffic | busiest server, first frame |",
          "|---|---|---|---|---|---|---|---|---|"]
    for r in runs:
        t.append("| %s | %d | %d | %s | %s | %.2f | %s | %d | %s |"
                 % (r["name"], r["servers"], r["ranks"], "yes" if r["lod"] else "no", mib(r["first"]),
                    r["dup"], mib(r["all"]), r["last_traffic_frame"], mib(r["busiest_first"])))
    t += ["", "## Per frame, all servers (MiB)", "",
          "| run | " + " | ".join(str(f) for f in range(a.frames)) + " |",
          "|---|" + "---|" * a.frames]
    for r in runs:
        t.append("| %s | " % r["name"] + " | ".join("%.1f" % (r["total"][f] / MIB) for f in range(a.frames)) + " |")
    t += ["", "Plots: `plots/`; data: `traffic.csv`, `runs.csv`; wall images: `images/`.", ""]
    with open(os.path.join(a.out, "table.md"), "w") as f:
        f.write("\n".join(t))


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--build", default=os.environ.get("TESSERA_BUILD_DIR", os.path.join(ROOT, "build")))
    p.add_argument("--out", default=os.path.join(ROOT, "out/paper"))
    p.add_argument("--quick", action="store_true", help="the small run of the tests")
    p.add_argument("--ranks", help="ranks of the ranks experiment (default 1,2,4,8,16,32)")
    p.add_argument("--servers", help="servers of the servers experiment (default 4,6,9,24)")
    p.add_argument("--lod-servers", help="servers of the LOD runs (default: the servers list)")
    p.add_argument("--dims", help="field size (default 640,256,256)")
    p.add_argument("--block", type=int, help="block edge (default 64)")
    p.add_argument("--frames", type=int, help="frames of the turn (default 18)")
    p.add_argument("--size", help="mural and window WxH (default 768x576)")
    p.add_argument("--render", choices=("egl", "null"), default="egl",
                   help="the servers' terminal SPU: egl renders, null only counts")
    p.add_argument("--matrix", action="store_true",
                   help="every number of servers with every number of ranks, not only the paper's two series")
    p.add_argument("--timeout", type=int, default=900, help="seconds one run may take")
    a = p.parse_args(argv)
    quick = {"ranks": "1,2", "servers": "4", "dims": "64,32,32", "block": 16, "frames": 4, "size": "256x192"}
    full = {"ranks": "1,2,4,8,16,32", "servers": "4,6,9,24", "dims": "640,256,256", "block": 64,
            "frames": 18, "size": "768x576"}
    for k, v in (quick if a.quick else full).items():
        if getattr(a, k) is None:
            setattr(a, k, v)
    try:
        ranks = int_list(a.ranks, "--ranks")
        servers = int_list(a.servers, "--servers")
        lod_servers = int_list(a.lod_servers, "--lod-servers") if a.lod_servers else servers
        try:
            w, h = (int(x) for x in a.size.split("x"))
        except ValueError:
            raise BenchError("--size '%s': WxH" % a.size)
        a.size = (w, h)
        dims = int_list(a.dims, "--dims")
        if len(dims) != 3 or any(d % a.block for d in dims):
            raise BenchError("--dims %s: three numbers, each a multiple of --block %d" % (a.dims, a.block))
        blocks = (dims[0] // a.block) * (dims[1] // a.block) * (dims[2] // a.block)
        source = dims[0] * dims[1] * dims[2] * 4
        # The paper varies the ranks on 6 servers and the servers with 6 ranks.
        a.main_servers = servers[0] if a.quick else 6
        a.main_ranks = max(ranks) if a.quick else 6
        for exe in ("bin/crlaunch", "bin/tessera-volren", "bin/crserver"):
            if not os.access(os.path.join(a.build, exe), os.X_OK):
                raise BenchError("%s not found: build first (bash tools/setup/build.sh)" % os.path.join(a.build, exe))
        plan = [(a.main_servers, r, False) for r in ranks]
        plan += [(s, a.main_ranks, False) for s in servers if (s, a.main_ranks, False) not in plan]
        if a.matrix:
            plan += [(s, r, False) for s in servers for r in ranks if (s, r, False) not in plan]
        plan += [(s, a.main_ranks, True) for s in lod_servers]
        work = os.path.join(a.out, "runs")
        os.makedirs(work, exist_ok=True)
        print("paper: %d runs into %s" % (len(plan), a.out), flush=True)
        runs = []
        with Xvfb():
            for s, r, lod in plan:
                runs.append(summarize(run_one(a, s, r, lod, work), source))
        write_outputs(a, runs, source, blocks)
    except (BenchError, subprocess.TimeoutExpired) as e:
        print("paper: %s" % e, file=sys.stderr)
        return 1
    with open(os.path.join(a.out, "table.md")) as f:
        print(f.read())
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
