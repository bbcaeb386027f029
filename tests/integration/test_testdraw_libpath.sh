#!/bin/bash
# The other way in: no LD_PRELOAD, but LD_LIBRARY_PATH on the directory where libGL.so.1 is
# the faker. The picture must equal the direct one and the print log must show the faker
# was really loaded.
source "$(dirname "$0")/lib.sh"
setup testdraw_libpath
require_file "$TESSERA_TESTDRAW" "$TESSERA_IMGCMP" "$TESSERA_GL_DIR/libGL.so.1" "$TESSERA_GL_DIR/libGL.so"
start_xvfb

for mode in visual fbconfig; do
  args=(--frames 2)
  [ $mode = fbconfig ] && args+=(--fbconfig)
  timeout -k 5 100 "$TESSERA_TESTDRAW" --out direct-$mode.png "${args[@]}" >direct-$mode.out 2>&1
  check_exit $? ok "tessera-testdraw direct ($mode)" || { show_tail direct-$mode.out; continue; }
  log=$PWD/print-$mode.log
  timeout -k 5 100 env LD_LIBRARY_PATH="$TESSERA_GL_DIR" CR_SPU_CHAIN=print,passthrough \
    CR_SPU_OPTIONS="print.file=$log" "$TESSERA_TESTDRAW" --out libpath-$mode.png "${args[@]}" \
    >libpath-$mode.out 2>libpath-$mode.err
  check_exit $? ok "tessera-testdraw with LD_LIBRARY_PATH ($mode)" || {
    show_tail libpath-$mode.err
    continue
  }
  cat direct-$mode.out libpath-$mode.out
  check_faker_stderr libpath-$mode.err
  same_image direct-$mode.png libpath-$mode.png --diff diff-$mode.png
  require_log "$log" || continue
  expect_lines "$log" '^glDrawArrays\(' '^glCallList\(' '^glTexImage2D\(' '^glReadPixels\(' \
    '^glXSwapBuffers\('
done
finish
