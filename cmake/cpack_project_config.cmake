# Read by cpack before it packages (CPACK_PROJECT_CONFIG_FILE): a package is for other machines,
# so it never holds a -march=native build (it would die with SIGILL on an older CPU).
if(CPACK_HANDSYNTH_NATIVE)
  message(FATAL_ERROR
          "handsynth: this build uses -march=native (HANDSYNTH_NATIVE=ON); a package must run on "
          "any x86-64 machine: configure a build with -DHANDSYNTH_NATIVE=OFF and run cpack there")
endif()
