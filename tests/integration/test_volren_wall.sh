#!/bin/bash
# The paper's parallel volume renderer (tessera-volren) on Tessera, through crlaunch:
#  - 4 ranks on the 2x2 wall of conf/volren-2x2.toml (each server's window shared by the 4
#    ranks' streams, blocks ordered by barriers) assemble the image 1 rank draws on 1 server,
#    within 1 per colour channel (llvmpipe's rounding at moved viewport origins, as in
#    integration.wall), every frame;
#  - every server swapped once per frame, though every rank swapped;
#  - the small run of the paper's experiment (bench/paper/paper.py --quick: a 64x32x32 field,
#    4 servers, 1 and 2 ranks, 4 frames, and LOD) writes its CSVs, plots and table, and its
#    figures hold what the paper found: the texture bytes do not depend on the ranks, the
#    first frame sends every block at least once, LOD sends less in the first frame.
source "$(dirname "$0")/lib.sh"
setup volren_wall
TESSERA_CRLAUNCH=${TESSERA_CRLAUNCH:-$TESSERA_BUILD_DIR/bin/crlaunch}
VOLREN=${TESSERA_VOLREN:-$TESSERA_BUILD_DIR/bin/tessera-volren}
REPO=$(cd "$(dirname "$0")/../.." && pwd)
require_file "$TESSERA_CRLAUNCH" "$VOLREN" "$TESSERA_IMGCMP" "$TESSERA_CRSERVER" "$TESSERA_CRWALL"
require_faker
start_xvfb

ARGS=(--dims 64,32,32 --block 16 --frames 4 --size 512x512)
cat >one.toml <<TOML
[[server]]
name = "one"
port = 0
chain = [{ spu = "perf", file = "\${OUT}/perf-\${SERVER}.jsonl" }, { spu = "render", backend = "egl" }]
TOML

timeout -k 5 450 "$TESSERA_CRLAUNCH" one.toml --out one -- "$VOLREN" "${ARGS[@]}" >one.out 2>&1
check_exit $? ok "1 rank on 1 server" || show_tail one.out
timeout -k 5 450 "$TESSERA_CRLAUNCH" "$REPO/conf/volren-2x2.toml" --out wall -- "$VOLREN" "${ARGS[@]}" \
  >wall.out 2>&1
check_exit $? ok "4 ranks on the 2x2 wall" || show_tail wall.out
n=$(grep -c '^end frames=4' wall.out)
[ "$n" = 4 ] || soft_fail "expected 4 ranks to end, $n did"
grep -q '^start rank=3 ranks=4 .*sync=cr bbox=on' wall.out ||
  soft_fail "rank 3 of 4 did not run with barriers and bounding boxes"
same_image one/wall.png wall/wall.png --tol 1 --diff diff-wall.png

# Every frame, not only the last: assemble each from the tiles.
for f in 0 1 2; do
  "$TESSERA_CRWALL" --config "$REPO/conf/volren-2x2.toml" --dir wall/frames --frame "$f" \
    --out "wall-$f.png" >"crwall-$f.out" 2>&1 || { soft_fail "crwall frame $f"; show_tail "crwall-$f.out"; }
  same_image "$(printf 'one/frames/frame-w1-%06d.png' "$f")" "wall-$f.png" --tol 1
done
for t in 0 1 2 3; do
  n=$(ls wall/frames/frame-tile$t-*.png 2>/dev/null | wc -l)
  [ "$n" = 4 ] || soft_fail "tile $t has $n frames, expected 4 (one combined swap per frame)"
done

# The small experiment.
timeout -k 5 500 python3 "$REPO/bench/paper/paper.py" --quick --build "$TESSERA_BUILD_DIR" --out paper \
  >paper.out 2>&1
check_exit $? ok "bench/paper/paper.py --quick" || show_tail paper.out
for f in traffic.csv runs.csv table.md plots/fig6-ranks.svg plots/fig7-servers.svg \
  plots/fig8-per-server.svg plots/fig12-lod.svg images/s4-r2.png; do
  [ -s "paper/$f" ] || soft_fail "paper/$f was not written"
done
python3 - paper/runs.csv paper/traffic.csv <<'PY' || soft_fail "the small experiment's figures are not what the paper found"
import csv, sys
runs = {r["run"]: r for r in csv.DictReader(open(sys.argv[1]))}
bad = []
if set(runs) != {"s4-r1", "s4-r2", "s4-r2-lod"}:
    sys.exit("runs: %s" % sorted(runs))
per = {}
for r in csv.DictReader(open(sys.argv[2])):
    per.setdefault(r["run"], {}).setdefault(int(r["frame"]), 0)
    per[r["run"]][int(r["frame"])] += int(r["texture_3d_bytes"])
if per["s4-r1"] != per["s4-r2"]:
    bad.append("1 and 2 ranks sent different texture bytes: %s vs %s" % (per["s4-r1"], per["s4-r2"]))
for name, r in runs.items():
    if int(r["first_frame_bytes"]) != per[name][0]:
        bad.append("%s: runs.csv and traffic.csv disagree" % name)
full, lod = runs["s4-r2"], runs["s4-r2-lod"]
if int(full["first_frame_bytes"]) < int(full["source_bytes"]):
    bad.append("the first frame sent less than the source: %s" % full)
if not int(lod["first_frame_bytes"]) < int(full["first_frame_bytes"]):
    bad.append("LOD did not send less in the first frame: %s vs %s" % (lod["first_frame_bytes"], full["first_frame_bytes"]))
print("\n".join(bad) or "paper figures ok: %s" % per)
sys.exit(1 if bad else 0)
PY
grep -q '^| traffic per frame against ranks .*identical in every frame |$' paper/table.md ||
  soft_fail "table.md does not say the traffic is identical for 1 and 2 ranks"
no_leftovers "crlaunch and paper.py"
finish
