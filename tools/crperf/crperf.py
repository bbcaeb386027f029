#!/usr/bin/python3
"""crperf: merges the perf SPU's files of one run, prints a summary per SPU instance and
draws per-frame plots per server as SVG (docs/perf.md is the row schema).

  crperf FILES... [--out DIR] [--counter NAME]... [--side app|server|all]

Each plot has one line per instance (the server's name, its host and pid) and a line for
their sum, with frames along x, like the per-server figures of Bethel et al. 2003. The
default plots are the 3D texture bytes and the bytes in per frame of the server side.
A NAME may be a glob (texture.bytes.*.3d adds image and subimage).
Standard library only.
"""

import argparse
import csv
import fnmatch
import json
import os
import sys
from xml.sax.saxutils import escape

SCHEMA = "tessera-perf"
VERSION = 1
DEFAULT_PLOTS = ["texture.bytes.*.3d", "net.bytes.in.wire"]
LABELS = ["host", "pid", "rank", "side", "server", "token", "instance", "position"]


class PerfError(Exception):
    pass


def read_jsonl(path, f):
    rows = []
    for n, line in enumerate(f, 1):
        line = line.strip()
        if not line:
            continue
        try:
            r = json.loads(line)
        except ValueError as e:
            raise PerfError("%s:%d: not JSON: %s" % (path, n, e))
        check_version(path, n, r.get("schema"), r.get("version"))
        rows.append(r)
    return rows


def read_csv(path, f):
    # Long format: one line per counter; lines of one row share every column but the last two.
    rows, index = [], {}
    reader = csv.reader(f)
    header = next(reader, None)
    want = ["version", "time"] + LABELS + ["peers", "frame", "trigger", "counter", "value"]
    if header != want:
        raise PerfError("%s: not a perf CSV file (header %s)" % (path, header))
    for n, rec in enumerate(reader, 2):
        if rec == header or not rec:
            continue
        if len(rec) != len(want):
            raise PerfError("%s:%d: %d fields, expected %d" % (path, n, len(rec), len(want)))
        d = dict(zip(want, rec))
        check_version(path, n, SCHEMA, int(d["version"]))
        key = tuple(rec[:-2])
        r = index.get(key)
        if r is None:
            r = {"schema": SCHEMA, "version": int(d["version"]), "time": float(d["time"]),
                 "peers": d["peers"].split() if d["peers"] else [], "frame": int(d["frame"]),
                 "trigger": d["trigger"], "counters": {}}
            for k in LABELS:
                r[k] = d[k]
            for k in ("pid", "rank", "instance", "position"):
                r[k] = int(r[k])
            index[key] = r
            rows.append(r)
        r["counters"][d["counter"]] = int(d["value"])
    return rows


def check_version(path, n, schema, version):
    if schema != SCHEMA or version != VERSION:
        raise PerfError("%s:%d: schema %r version %r; this crperf reads %s version %d"
                        % (path, n, schema, version, SCHEMA, VERSION))


def read(path):
    try:
        with open(path, newline="") as f:
            head = f.read(1)
            f.seek(0)
            return read_jsonl(path, f) if head == "{" else read_csv(path, f)
    except OSError as e:
        raise PerfError("cannot read %s: %s" % (path, e.strerror))


def instance_key(r):
    return (r["side"], r["server"], r["host"], r["pid"], r["instance"], r["position"])


def instance_name(key, keys):
    side, server, host, pid, instance, position = key
    name = server
    same = [k for k in keys if k[1] == server]
    if len(same) > 1:
        name += "@%s:%d" % (host, pid)
        if len([k for k in same if k[2:4] == key[2:4]]) > 1:
            name += "#%d" % instance
    return name


def total(counters, pattern):
    if any(c in pattern for c in "*?["):
        return sum(v for k, v in counters.items() if fnmatch.fnmatchcase(k, pattern))
    return counters.get(pattern, 0)


class Instance:
    def __init__(self, key):
        self.key = key
        self.rows = []

    def totals(self):
        """The exit row's totals, else the sum of the rows (the program did not exit cleanly)."""
        exits = [r for r in self.rows if r["trigger"] == "exit"]
        if exits:
            return exits[-1]["counters"], True
        s = {}
        for r in self.rows:
            for k, v in r["counters"].items():
                s[k] = s.get(k, 0) + v
        return s, False

    def per_frame(self, pattern):
        """frame -> the counter's sum over the rows of that frame (exit rows left out)."""
        f = {}
        for r in self.rows:
            if r["trigger"] == "exit":
                continue
            f[r["frame"]] = f.get(r["frame"], 0) + total(r["counters"], pattern)
        return f


def merge(paths):
    instances = {}
    for p in paths:
        for r in read(p):
            k = instance_key(r)
            instances.setdefault(k, Instance(k)).rows.append(r)
    for i in instances.values():
        i.rows.sort(key=lambda r: (r["time"], r["frame"]))
    return [instances[k] for k in sorted(instances, key=lambda k: (k[0] != "app",) + k[1:])]


SUMMARY = [
    ("frames", "frames"),
    ("calls", "calls.total"),
    ("vertices", "vertices.total"),
    ("primitives", "primitives.total"),
    ("tex 1D B", "texture.bytes.*.1d"),
    ("tex 2D B", "texture.bytes.*.2d"),
    ("tex 3D B", "texture.bytes.*.3d"),
    ("buffer B", "buffer.bytes.[ds]*"),
    ("lists", "lists.called"),
    ("in B", "net.bytes.in.wire"),
    ("out B", "net.bytes.out.wire"),
    ("round trips", "round_trips"),
    ("swap ms", "time_ns.swap"),
]


def summary(instances, out):
    keys = [i.key for i in instances]
    head = ["side", "instance"] + [h for h, _ in SUMMARY]
    table = [head]
    for i in instances:
        t, clean = i.totals()
        row = [i.key[0], instance_name(i.key, keys) + ("" if clean else " (no exit row)")]
        for h, pattern in SUMMARY:
            v = total(t, pattern)
            row.append("%.1f" % (v / 1e6) if h.endswith("ms") else str(v))
        table.append(row)
    widths = [max(len(r[c]) for r in table) for c in range(len(head))]
    for n, r in enumerate(table):
        cells = [r[c].ljust(widths[c]) if c < 2 else r[c].rjust(widths[c]) for c in range(len(r))]
        out.write("  ".join(cells).rstrip() + "\n")
        if n == 0:
            out.write("  ".join("-" * w for w in widths) + "\n")


COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2",
           "#17becf", "#7f7f7f", "#bcbd22"]


def nice_max(v):
    if v <= 0:
        return 1
    p = 1
    while p * 10 <= v:
        p *= 10
    for m in (1, 2, 5, 10):
        if m * p >= v:
            return m * p
    return 10 * p


def human(v):
    for unit, div in (("G", 1e9), ("M", 1e6), ("k", 1e3)):
        if abs(v) >= div:
            return ("%.3g" % (v / div)) + unit
    return "%g" % v


def svg_plot(title, series, path):
    """series: [(name, {frame: value})]; one polyline each, frames along x."""
    w, h, left, right, top, bottom = 720, 400, 80, 180, 40, 50
    pw, ph = w - left - right, h - top - bottom
    frames = sorted({f for _, s in series for f in s})
    fmin, fmax = (frames[0], frames[-1]) if frames else (0, 1)
    if fmax == fmin:
        fmax = fmin + 1
    ymax = nice_max(max([v for _, s in series for v in s.values()] + [0]))

    def x(f):
        return left + (f - fmin) * pw / (fmax - fmin)

    def y(v):
        return top + ph - v * ph / ymax

    o = ['<svg xmlns="http://www.w3.org/2000/svg" width="%d" height="%d" '
         'viewBox="0 0 %d %d" font-family="sans-serif" font-size="12">' % (w, h, w, h),
         '<rect x="0" y="0" width="%d" height="%d" fill="white"/>' % (w, h),
         '<text x="%d" y="22" font-size="15">%s</text>' % (left, escape(title))]
    for k in range(5):
        v = ymax * k / 4
        o.append('<line x1="%d" y1="%.1f" x2="%d" y2="%.1f" stroke="#ddd"/>'
                 % (left, y(v), left + pw, y(v)))
        o.append('<text x="%d" y="%.1f" text-anchor="end">%s</text>' % (left - 6, y(v) + 4, human(v)))
    step = max(1, (fmax - fmin + 9) // 10)
    for f in range(fmin, fmax + 1, step):
        o.append('<line x1="%.1f" y1="%d" x2="%.1f" y2="%d" stroke="#999"/>'
                 % (x(f), top + ph, x(f), top + ph + 4))
        o.append('<text x="%.1f" y="%d" text-anchor="middle">%d</text>' % (x(f), top + ph + 18, f))
    o.append('<text x="%d" y="%d" text-anchor="middle">frame</text>' % (left + pw / 2, h - 8))
    o.append('<rect x="%d" y="%d" width="%d" height="%d" fill="none" stroke="black"/>'
             % (left, top, pw, ph))
    for n, (name, s) in enumerate(series):
        colour = COLOURS[n % len(COLOURS)]
        pts = " ".join("%.1f,%.1f" % (x(f), y(s.get(f, 0))) for f in frames)
        o.append('<polyline fill="none" stroke="%s" stroke-width="2" points="%s"/>' % (colour, pts))
        for f in frames:
            o.append('<circle cx="%.1f" cy="%.1f" r="2.5" fill="%s"/>' % (x(f), y(s.get(f, 0)), colour))
        ly = top + 14 + 18 * n
        o.append('<line x1="%d" y1="%d" x2="%d" y2="%d" stroke="%s" stroke-width="2"/>'
                 % (left + pw + 12, ly - 4, left + pw + 32, ly - 4, colour))
        o.append('<text x="%d" y="%d">%s</text>' % (left + pw + 38, ly, escape(name)))
    o.append("</svg>")
    with open(path, "w") as f:
        f.write("\n".join(o) + "\n")


def file_name(pattern, side):
    safe = "".join(c if c.isalnum() or c in "._-" else "_" for c in pattern.replace("*", "all"))
    return "perf-%s-%s.svg" % (side, safe)


def plots(instances, patterns, side, out_dir):
    written = []
    keys = [i.key for i in instances]
    sides = ["app", "server"] if side == "all" else [side]
    for s in sides:
        chosen = [i for i in instances if i.key[0] == s]
        if not chosen:
            continue
        for pattern in patterns:
            series = [(instance_name(i.key, keys), i.per_frame(pattern)) for i in chosen]
            if len(series) > 1:
                all_frames = {}
                for _, f in series:
                    for k, v in f.items():
                        all_frames[k] = all_frames.get(k, 0) + v
                series.append(("all " + ("servers" if s == "server" else "apps"), all_frames))
            path = os.path.join(out_dir, file_name(pattern, s))
            where = "inbound at" if s == "server" else "from"
            svg_plot("%s per frame, %s each %s" % (pattern, where, "server" if s == "server" else "app"),
                     series, path)
            written.append(path)
    return written


def main(argv):
    ap = argparse.ArgumentParser(prog="crperf", description=__doc__.split("\n\n")[0])
    ap.add_argument("files", nargs="+", help="perf files (.jsonl or .csv) of one run")
    ap.add_argument("--out", default=".", help="where the SVG plots go (default: here)")
    ap.add_argument("--counter", action="append", default=[],
                    help="a counter (or glob) to plot per frame; repeatable")
    ap.add_argument("--side", choices=["app", "server", "all"], default="server",
                    help="whose rows to plot (default: server)")
    a = ap.parse_args(argv)
    try:
        instances = merge(a.files)
    except PerfError as e:
        sys.stderr.write("crperf: %s\n" % e)
        return 1
    if not instances:
        sys.stderr.write("crperf: no rows in %s\n" % ", ".join(a.files))
        return 1
    summary(instances, sys.stdout)
    os.makedirs(a.out, exist_ok=True)
    for p in plots(instances, DEFAULT_PLOTS + a.counter, a.side, a.out):
        sys.stdout.write("plot: %s\n" % p)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
