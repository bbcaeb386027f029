#!/bin/bash
# tessera-testdraw through the faker with LD_PRELOAD must draw exactly the picture it draws
# directly: with glXChooseVisual and with glXChooseFBConfig, over several frames, with and
# without the print SPU in the chain. The print log must show the commands whose client
# memory the faker has to size and copy.
source "$(dirname "$0")/lib.sh"
setup testdraw_preload
require_file "$TESSERA_TESTDRAW" "$TESSERA_IMGCMP"
require_faker
start_xvfb

# draw NAME WRAPPER... -- ARGS...: one run of tessera-testdraw, output in NAME.png/.out/.err
draw() {
  local name=$1 wrap=()
  shift
  while [ "$1" != -- ]; do
    wrap+=("$1")
    shift
  done
  shift
  timeout -k 5 100 "${wrap[@]}" "$TESSERA_TESTDRAW" --out "$name.png" "$@" >"$name.out" 2>"$name.err"
  local rc=$?
  cat "$name.out"
  check_exit $rc ok "tessera-testdraw $* ($name)" || { show_tail "$name.err"; return 1; }
  [ "${#wrap[@]}" = 0 ] || check_faker_stderr "$name.err"
  [ -s "$name.png" ] || { soft_fail "$name: no picture written"; return 1; }
}

for mode in visual fbconfig; do
  args=()
  [ $mode = fbconfig ] && args=(--fbconfig)
  for frames in 1 3; do
    tag=$mode-$frames
    draw "direct-$tag" -- "${args[@]}" --frames $frames || continue
    log=$PWD/print-$tag.log
    faked print,passthrough "print.file=$log"
    draw "print-$tag" "${FAKED[@]}" -- "${args[@]}" --frames $frames &&
      same_image "direct-$tag.png" "print-$tag.png" --diff "diff-print-$tag.png"
    faked passthrough
    draw "pass-$tag" "${FAKED[@]}" -- "${args[@]}" --frames $frames &&
      same_image "direct-$tag.png" "pass-$tag.png" --diff "diff-pass-$tag.png"
    require_log "$log" || continue
    expect_lines "$log" '^glDrawArrays\(' '^glDrawElements\(' '^glCallList\(' '^glCallLists\(' \
      '^glNewList\(' '^glTexImage2D\(' '^glTexSubImage2D\(' '^glDrawPixels\(' '^glBitmap\(' \
      '^glReadPixels\(' '^glBegin\(GL_TRIANGLES\)$' '^glGetError\(\) = GL_NO_ERROR$'
    swaps=$(grep -c '^glXSwapBuffers(' "$log")
    [ "$swaps" = "$frames" ] || soft_fail "$log: $swaps glXSwapBuffers for $frames frames"
    if [ $mode = fbconfig ]; then
      expect_lines "$log" '^glXChooseFBConfig\(' '^glXCreateNewContext\(' '^glXMakeContextCurrent\('
    else
      expect_lines "$log" '^glXChooseVisual\(' '^glXCreateContext\(' '^glXMakeCurrent\('
    fi
  done
done
finish
