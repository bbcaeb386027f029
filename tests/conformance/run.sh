#!/bin/bash
# The conformance run (tests/conformance/README.md): piglit's tests of GL 1.0-3.3, GLSL
# 1.10-1.50 and the extensions programs lean on, directly, through one crserver and through
# a 2x2 wall; a table per suite, the regressions by name, compared with expectations/.
#
#   bash tests/conformance/run.sh [--suites A,B] [--quick] [--out DIR] [--jobs N]
#        [--timeout S] [--modes direct,one,wall] [--tests FILE] [--results-dir DIR]
#        [--platform glx|x11_egl]
#
#   --suites     a comma-separated subset of `conform.py suites` (default: all)
#   --quick      every 25th test of the sample: minutes, for trying the machinery
#   --out        where results go (default build/conformance); its runs are replaced
#   --jobs       concurrent tests (default 2); piglit runs one more beside them
#   --timeout    seconds per test before piglit kills it (default 300)
#   --modes      which runs (default direct,one,wall)
#   --tests      run exactly these test names (one per line) instead of a suite selection
#   --platform   piglit's platform (default glx; the egl suite needs x11_egl, on which
#                piglit runs EGL programs through EGL on X11)
#   --results-dir  also write each mode's regressions, with commands and first error
#                lines, as MODE.md there (e.g. /work/conform-results)
# Exit status 0 only if every run ran and the regressions are exactly the expected ones.

CONFORM_DIR=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
source "$CONFORM_DIR/../integration/lib.sh"
source "$CONFORM_DIR/slots.sh"

command_line="bash tests/conformance/run.sh $*"
suites="" quick=() out=$TESSERA_BUILD_DIR/conformance jobs=2 timeout=300
modes=direct,one,wall tests="" results_dir=""
while [ $# -gt 0 ]; do
  case $1 in
    --suites) suites=$2; shift ;;
    --quick) quick=(--quick) ;;
    --out) out=$2; shift ;;
    --jobs) jobs=$2; shift ;;
    --timeout) timeout=$2; shift ;;
    --modes) modes=$2; shift ;;
    --tests) tests=$(readlink -f "$2"); shift ;;
    --results-dir) results_dir=$2; shift ;;
    --platform) export PIGLIT_RUN_PLATFORM=$2; shift ;;
    -h | --help) sed -n '2,/^$/p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) fail "unknown argument $1 (see --help)" ;;
  esac
  shift
done
require_faker
require_cmd piglit
require_file "$TESSERA_CRSERVER" "$CONFORM_PIGLIT/bin/shader_runner"

mkdir -p "$out" || fail "cannot create $out"
out=$(cd "$out" && pwd)
cd "$out" || fail "cannot enter $out"
# Only the runs asked for are replaced: --modes one,wall compares with an earlier direct run.
for mode in ${modes//,/ }; do
  rm -rf "$mode" "$mode.log" "$mode-rerun" "$mode-rerun.log" "$mode-lost.txt" \
    "$mode-server-deaths.txt" "slots-$mode"
done
rm -f table.md
say "conformance run in $out"

if [ -n "$tests" ]; then
  grep -v '^#' "$tests" | sed 's/[[:space:]]*#.*//' | grep . >tests.txt
else
  /usr/bin/python3 "$CONFORM_DIR/conform.py" list --suites "$suites" "${quick[@]}" \
    --out tests.txt >/dev/null || fail "cannot list the tests"
fi
say "$(grep -c . tests.txt) tests, modes $modes, $jobs jobs, timeout $timeout s"
start_xvfb
t0=$(date +%s)

# TESSERA_PRELOAD (lib.sh): the faker, after the sanitizer runtime in a sanitizer build.
faker_env=("LD_PRELOAD=$TESSERA_PRELOAD" "CR_SPU_DIR=$TESSERA_SPU_DIR")
report=(--tests tests.txt --direct direct --out . --expectations "$CONFORM_DIR/expectations")
[ -n "$results_dir" ] && report+=(--results-dir "$results_dir")
for mode in ${modes//,/ }; do
  case $mode in
    direct)
      piglit_run direct tests.txt "$jobs" "$timeout"
      ;;
    one | wall)
      start_slots "$mode" $((jobs + 1)) "slots-$mode"
      piglit_run "$mode" tests.txt "$jobs" "$timeout" "${faker_env[@]}" \
        "CR_SPU_CHAIN=$SLOT_CHAIN" "CR_SERVER_SLOTS=$out/slots-$mode"
      check_slots "$mode"
      stop_slots
      report+=("--$mode" "$mode" --env "$mode" \
        "LD_PRELOAD=$TESSERA_PRELOAD CR_SPU_CHAIN=$SLOT_CHAIN CR_SPU_OPTIONS='$(tr '\n' ';' <"slots-$mode/slot-0" | sed 's/;$//')' (the options of one of the run's slots; by hand, start servers of your own) PIGLIT_PLATFORM=${PIGLIT_RUN_PLATFORM:-glx} PIGLIT_SOURCE_DIR=$CONFORM_PIGLIT")
      ;;
    *) fail "unknown mode $mode (direct, one, wall)" ;;
  esac
done
say "all runs: $(($(date +%s) - t0)) s"
[ -d direct ] || fail "the direct run is needed for the comparison (--modes direct,...)"
/usr/bin/python3 "$CONFORM_DIR/conform.py" report "${report[@]}" \
  --command "$command_line (in $(($(date +%s) - t0)) s)" || it_failed=1
finish
