# Integration tests: real programs (glxgears, glxinfo, glmark2, glretrace, tessera-testdraw)
# run unmodified through the faker on a private Xvfb each. Run them with
#   ctest --test-dir build -L integration [-j2]
# The scripts take their paths from the environment below (see lib.sh).
set(TESSERA_IT_ENV
    TESSERA_BUILD_DIR=${CMAKE_BINARY_DIR}
    TESSERA_FAKER=${CMAKE_BINARY_DIR}/lib/libcrfaker.so
    TESSERA_GL_DIR=${CMAKE_BINARY_DIR}/lib/gl
    TESSERA_SPU_DIR=${CMAKE_BINARY_DIR}/lib/spu
    TESSERA_SYSTEM_GL=${TESSERA_SYSTEM_GL}
    TESSERA_TESTDRAW=$<TARGET_FILE:tessera-testdraw>
    TESSERA_IMGCMP=$<TARGET_FILE:crimgcmp>
    TESSERA_CRSERVER=$<TARGET_FILE:crserver>
    TESSERA_CRREPLAY=$<TARGET_FILE:crreplay>
    TESSERA_CRWALL=$<TARGET_FILE:crwall>
    TESSERA_VOLREN=$<TARGET_FILE:tessera-volren>
    TESSERA_RANKS=$<TARGET_FILE:tessera-ranks>
    TESSERA_GLVND_PROBE=$<TARGET_FILE:tessera-glvnd-probe>
    TESSERA_WORK_ROOT=${CMAKE_CURRENT_BINARY_DIR}/work)

# Under a sanitizer our code runs a few times slower (Mesa, which is not instrumented, does not).
set(TESSERA_IT_TIMEOUT_SCALE 1)
if(TESSERA_SANITIZE)
  set(TESSERA_IT_TIMEOUT_SCALE 4)
endif()
function(tessera_it_timeout seconds)
  math(EXPR t "${seconds} * ${TESSERA_IT_TIMEOUT_SCALE}")
  set_tests_properties(${ARGN} PROPERTIES TIMEOUT ${t})
endfunction()

# tessera_integration_test(NAME [SCRIPT ARGS...]): test_NAME.sh, or test_SCRIPT.sh ARGS.
function(tessera_integration_test name)
  set(script ${name})
  set(args ${ARGN})
  if(args)
    list(POP_FRONT args script)
  endif()
  add_test(NAME integration.${name}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_${script}.sh ${args})
  set_tests_properties(integration.${name} PROPERTIES
    LABELS integration
    ENVIRONMENT "${TESSERA_IT_ENV}"
    SKIP_RETURN_CODE 77)
  # A hang's limit only, far beyond what a loaded machine needs.
  tessera_it_timeout(900 integration.${name})
endfunction()

tessera_integration_test(imgcmp)
tessera_integration_test(glxgears)
tessera_integration_test(glxinfo)
tessera_integration_test(glmark2)
tessera_integration_test(glretrace)
tessera_integration_test(testdraw_preload)
tessera_integration_test(testdraw_libpath)
tessera_integration_test(print_filter)
tessera_integration_test(bad_spu)
tessera_integration_test(config)
tessera_integration_test(stream)
tessera_integration_test(stream_pixels)
tessera_integration_test(stream_glmark2)
tessera_integration_test(render_glx)
tessera_integration_test(wall)
tessera_integration_test(multisample)
tessera_integration_test(gles)
tessera_integration_test(egl)
# piglit's EGL tests (x11_egl platform) through one server and the wall.
tessera_integration_test(egl_piglit)
tessera_integration_test(glx_query)
# Several contexts at one window, one context at several, several threads (piglit GLX tests).
tessera_integration_test(glx_contexts)
# GLX pixmaps: the X pixmap gets the servers' picture (XGetImage), one server and the wall.
tessera_integration_test(glx_pixmap)
# The faker as glvnd's GLX and EGL vendor, without LD_PRELOAD.
tessera_integration_test(glvnd)
tessera_integration_test(perf)
tessera_integration_test(sync)
tessera_integration_test(crwall)
tessera_integration_test(launch)
tessera_integration_test(launch_cleanup)
tessera_integration_test(launch_examples)
tessera_integration_test(launch_ssh)
tessera_integration_test(wall_programs)
tessera_integration_test(piglit_stream)
tessera_integration_test(piglit_wall)
# GL 3.x piglit tests (data/piglit-modern.txt) through one server and through the wall.
tessera_integration_test(piglit_modern)
# crlaunch with the example configurations as they stand, for piglit, glmark2 and glretrace.
tessera_integration_test(launch_programs_one launch_programs one-server)
tessera_integration_test(launch_programs_wall launch_programs wall-2x2)
# Four runs of the piglit list each (direct and through, both modes). They take 2-5 minutes;
# the limit is for a hang only.
tessera_it_timeout(2400 integration.piglit_stream integration.piglit_wall integration.piglit_modern
                   integration.launch_programs_one integration.launch_programs_wall)
tessera_it_timeout(1800 integration.wall_programs)
tessera_integration_test(threads)
tessera_integration_test(volren_direct)
tessera_integration_test(volren_wall)
tessera_integration_test(wall_queries)
tessera_integration_test(wall_barrier)
tessera_integration_test(vtk)
tessera_integration_test(gliv)
# glxdemo's and glxgears' own windows (xwd) through one server and the wall.
tessera_integration_test(window_show)
# 1000 clients that vanish in every way a client can, while a program draws throughout.
tessera_integration_test(soak)
# Shared secrets and the encrypted channel, one server and a wall; refused set-ups.
tessera_integration_test(secure)
# One client past its memory cap gets GL_OUT_OF_MEMORY; another draws on, every frame.
tessera_integration_test(memory_cap)
# The heaviest tests each keep both cores busy (a wall of four servers and a program, over
# and over): one at a time, so that none of them runs on a machine the others have loaded.
set_tests_properties(integration.piglit_stream integration.piglit_wall integration.piglit_modern
                     integration.launch_programs_one integration.launch_programs_wall
                     integration.wall_programs integration.volren_wall integration.vtk
                     integration.gliv integration.window_show integration.soak
                     PROPERTIES RESOURCE_LOCK both_cores)
# A fixed slice of the conformance run (tests/conformance/slice.txt) in three runs, in the
# default run (measured: 106 s); it runs two piglit tests at once itself, so it runs alone.
# Alone: ctest --test-dir build -L conformance-slice --output-on-failure
tessera_integration_test(conformance_slice)
set_tests_properties(integration.conformance_slice PROPERTIES
                     LABELS "integration;conformance-slice" TIMEOUT 3600 RUN_SERIAL TRUE)
