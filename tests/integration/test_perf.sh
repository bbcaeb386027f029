#!/bin/bash
# The perf SPU on both sides of a stream, and crperf on what it wrote.
#  - tessera-testdraw --scene perf (known numbers of vertices per mode and kind of draw,
#    texture and buffer bytes, display lists; see perf_scene() in tests/programs/testdraw.cpp)
#    runs through perf,pack into a crserver whose chain is perf,render. Both sides' rows must
#    have exactly those numbers, frame by frame: the app side counts what the program called,
#    the server side what arrived (client-array draws arrive as draws from scratch buffer
#    objects). What the app sent in a frame is what the server received in it, byte for byte.
#  - the program's request for a dump (glChromiumParameteriCR(GL_PERF_DUMP_COUNTERS_CR))
#    gives a row on both sides; its token (GL_PERF_SET_TOKEN_CR) labels the app's rows.
#  - the same program through perf,null writing CSV with every=0: only the request and exit
#    rows, and the same totals.
#  - crperf merges the files, prints the summary and writes well-formed SVG plots.
source "$(dirname "$0")/lib.sh"
setup perf
require_file "$TESSERA_TESTDRAW" "$TESSERA_CRSERVER" "$TESSERA_BUILD_DIR/bin/crperf"
require_faker
require_cmd python3
start_xvfb

mkdir -p frames
"$TESSERA_CRSERVER" --listen tcp://127.0.0.1:0 --port-file server.port --chain perf,render \
  --options "perf.file=$PWD/server-{instance}.jsonl;render.frame_dir=$PWD/frames" \
  >server.log 2>&1 </dev/null &
server_pid=$!
it_pids+=("$server_pid")
for _ in $(seq 500); do
  [ -s server.port ] && break
  sleep 0.1
done
[ -s server.port ] || { show_tail server.log; fail "crserver did not start"; }
ADDR=$(cat server.port)
say "crserver with perf,render on $ADDR"

# pack.show=false: the frames pack reads back for the program's window (crReadFrame) are
# round trips the server's perf counts and the app's, in front of pack, never sees.
faked perf,pack "perf.file=$PWD/app.jsonl;pack.server=$ADDR;pack.swap_sync=true;pack.show=false"
timeout -k 5 150 "${FAKED[@]}" "$TESSERA_TESTDRAW" --scene perf --frames 3 >app.out 2>app.err
check_exit $? ok "tessera-testdraw --scene perf through perf,pack" || show_tail app.err
# pack cannot carry glChromiumParametervCR yet (docs/wire-format.md) and says so; perf has
# already taken the token from it.
grep -v 'glChromiumParametervCR: cannot be sent through the stream' app.err >app.err.checked
check_faker_stderr app.err.checked

# The server's chain serves every client; its perf writes the exit row when the server stops.
kill -TERM "$server_pid"
for _ in $(seq 500); do
  kill -0 "$server_pid" 2>/dev/null || break
  sleep 0.1
done
require_log app.jsonl && require_log server-1.jsonl && {
  python3 - app.jsonl server-1.jsonl <<'EOF' || soft_fail "the perf rows are not what the scene did"
import json, sys

def rows(path):
    return [json.loads(l) for l in open(path) if l.strip()]

app, server = rows(sys.argv[1]), rows(sys.argv[2])
bad = []

def check(what, got, want):
    if got != want:
        bad.append("%s: got %r, expected %r" % (what, got, want))

FAMILIES = ("vertices.", "primitives.", "texture.", "lists.", "buffer.")

def exact(counters):
    return {k: v for k, v in counters.items() if k.startswith(FAMILIES)}

def add(*ds):
    s = {}
    for d in ds:
        for k, v in d.items():
            s[k] = s.get(k, 0) + v
    return s

def draws(kind_mode_counts):
    d = {}
    for (kind, mode), (v, p) in kind_mode_counts.items():
        d["vertices.%s.%s" % (kind, mode)] = v
        d["primitives.%s.%s" % (kind, mode)] = p
    return d

immediate = {("immediate", "GL_TRIANGLES"): (6, 2), ("immediate", "GL_LINE_STRIP"): (5, 4),
             ("immediate", "GL_POINTS"): (3, 3)}
uploads = {"texture.bytes.subimage.1d": 64, "texture.bytes.subimage.2d": 192,
           "texture.bytes.subimage.3d": 128, "buffer.bytes.subdata": 12}
lists = {("list", "GL_QUADS"): (12, 3), ("list", "GL_TRIANGLES"): (3, 1)}
rest = {"lists.called": 4, "vertices.total": 51, "primitives.total": 21}
setup = {"texture.bytes.image.1d": 256, "texture.bytes.image.2d": 3072,
         "texture.bytes.image.3d": 8192, "lists.defined": 2, "buffer.bytes.data": 36,
         "buffer.bytes.allocated": 36}
setup.update(draws({("compiled", "GL_QUADS"): (4, 1), ("compiled", "GL_TRIANGLES"): (3, 1)}))
# The app calls glDrawArrays/glDrawElements on client arrays; pack sends the arrays' used
# range as scratch buffer objects and the same draws (wire-format.md, "Client vertex arrays"),
# so the server counts array draws too, and 64 more bytes of buffer data a frame.
app_arrays = {("arrays", "GL_TRIANGLE_STRIP"): (4, 2), ("indexed", "GL_TRIANGLES"): (6, 2),
              ("instanced", "GL_TRIANGLES"): (12, 4)}
server_arrays = app_arrays
scratch = {"buffer.bytes.subdata": 64, "buffer.bytes.allocated": 64}
request_part = add(draws(immediate), uploads, {"vertices.total": 14, "primitives.total": 9})

for side, rs, arrays in (("app", app, app_arrays), ("server", server, server_arrays)):
    frame = add(draws(immediate), uploads, draws(lists), rest)
    if side == "server":
        frame = add(frame, scratch)
    for (kind, mode), (v, p) in arrays.items():
        frame = add(frame, {"vertices.%s.%s" % (kind, mode): v, "primitives.%s.%s" % (kind, mode): p})
    triggers = [(r["frame"], r["trigger"]) for r in rs]
    check(side + " rows", triggers, [(0, "swap"), (1, "request"), (1, "swap"), (2, "swap"), (3, "exit")])
    if len(rs) != 5:
        continue
    for k in range(3):
        got = add(*[exact(r["counters"]) for r in rs if r["frame"] == k and r["trigger"] != "exit"])
        check("%s frame %d" % (side, k), got, add(frame, setup) if k == 0 else frame)
        check("%s frame %d frames" % (side, k),
              sum(r["counters"]["frames"] for r in rs if r["frame"] == k), 1)
        cc = add(*[r["counters"] for r in rs if r["frame"] == k])
        for cmd, n in (("glCallList", 2), ("glCallLists", 1), ("glDrawArraysInstanced", 1)):
            check("%s frame %d calls of %s" % (side, k, cmd), cc.get("calls.command." + cmd), n)
    check(side + " request row", exact(rs[1]["counters"]), request_part)
    check(side + " exit row", exact(rs[4]["counters"]), add(setup, frame, frame, frame))
    check(side + " exit frames", rs[4]["counters"]["frames"], 3)
    for r in rs:
        check(side + " version", (r["schema"], r["version"]), ("tessera-perf", 1))
        check(side + " side", r["side"], side)
        check(side + " peers", len(r["peers"]), 1)

for r in app:
    check("app token", r["token"], "testdraw-perf")
    check("app server label", r["server"], "app")
for r in server:
    check("server label", r["server"], "crserver")
    check("server instance", r["instance"], 1)

if len(app) == 5 and len(server) == 5:
    def per_frame(rs, k, name):
        return sum(r["counters"].get(name, 0) for r in rs if r["frame"] == k and r["trigger"] != "exit")
    for k in range(3):
        out, into = per_frame(app, k, "net.bytes.out.wire"), per_frame(server, k, "net.bytes.in.wire")
        check("frame %d: bytes the app sent vs the server received" % k, out, into)
        if out <= 0:
            bad.append("frame %d: no bytes counted" % k)
    # One glGetError a frame and the swap's glFinish; frame 0 also the set-up's glGetError.
    check("app round trips per frame", [per_frame(app, k, "round_trips") for k in range(3)], [3, 2, 2])
    check("round trips, app vs server", app[4]["counters"].get("round_trips"),
          server[4]["counters"].get("round_trips"))

for b in bad:
    print("FAIL: " + b, file=sys.stderr)
print("perf rows checked: %d app, %d server, %d problems" % (len(app), len(server), len(bad)))
sys.exit(1 if bad else 0)
EOF
}

# The same program with no server: CSV, dumps only when the program asks, and at exit.
# The token option is replaced by the program's GL_PERF_SET_TOKEN_CR.
faked perf,null "perf.file=$PWD/null-{pid}.csv;perf.format=csv;perf.every=0;perf.token=solo"
timeout -k 5 150 "${FAKED[@]}" "$TESSERA_TESTDRAW" --scene perf --frames 3 >null.out 2>null.err
check_exit $? ok "tessera-testdraw --scene perf through perf,null" || show_tail null.err
check_faker_stderr null.err
csv=$(ls null-*.csv 2>/dev/null | head -n1)
if require_log "$csv"; then
  triggers=$(cut -d, -f13 "$csv" | sed 1d | sort -u | tr '\n' ' ')
  [ "$triggers" = "exit request " ] || soft_fail "$csv has rows of triggers '$triggers', expected exit and request"
  expect_lines "$csv" ',testdraw-perf,0,0,,1,request,vertices\.immediate\.GL_TRIANGLES,12$' \
    ',testdraw-perf,0,0,,1,request,vertices\.total,65$' \
    ',testdraw-perf,0,0,,3,exit,texture\.bytes\.image\.3d,8192$' \
    ',testdraw-perf,0,0,,3,exit,vertices\.total,153$'
fi

# crperf: one summary line per instance, and SVG plots a browser can read.
"$TESSERA_BUILD_DIR/bin/crperf" app.jsonl server-1.jsonl "$csv" --out plots --side all \
  --counter vertices.total >crperf.out 2>crperf.err
check_exit $? ok "crperf" || show_tail crperf.err
cat crperf.out
expect_lines crperf.out \
  '^side +instance +frames +calls +vertices +primitives +tex 1D B +tex 2D B +tex 3D B' \
  '^server +crserver +3 +[0-9]+ +153 +63 +448 +3648 +8576 +264 +12 ' \
  '^app +app@[^ ]+ +3 +[0-9]+ +153 +63 +448 +3648 +8576 +72 +12 ' \
  '^plot: plots/perf-server-texture\.bytes\.all\.3d\.svg$' '^plot: plots/perf-server-net\.bytes\.in\.wire\.svg$'
[ "$(grep -c '^app ' crperf.out)" = 2 ] || soft_fail "crperf: expected two app instances (pack and null runs)"
python3 - plots <<'EOF' || soft_fail "crperf's plots are not well-formed SVG with the frames"
import glob, os, sys
import xml.etree.ElementTree as ET
ns = "{http://www.w3.org/2000/svg}"
files = sorted(glob.glob(os.path.join(sys.argv[1], "*.svg")))
if len(files) != 6:
    sys.exit("expected 6 plots, found %s" % files)
for f in files:
    root = ET.parse(f).getroot()
    if root.tag != ns + "svg":
        sys.exit("%s: root is %s" % (f, root.tag))
    lines = root.findall(ns + "polyline")
    if not lines or any(len(p.get("points").split()) != 3 for p in lines):
        sys.exit("%s: expected lines of 3 frames" % f)
# The server's 3D texture plot: 8192 + 128 bytes in frame 0, then 128 a frame.
texts = [t.text for t in ET.parse(os.path.join(sys.argv[1], "perf-server-texture.bytes.all.3d.svg")).getroot().iter(ns + "text")]
if "crserver" not in texts:
    sys.exit("the 3D texture plot has no crserver line: %s" % texts)
print("plots ok: %d files" % len(files))
EOF
finish
