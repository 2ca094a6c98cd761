# Sanitizer and fuzzing builds (.ci/sanitize, .ci/fuzz), each in its own build
# folder; with neither option set (the Release build in build/) nothing here
# changes a flag.
#
#   SCALES_SANITIZE=address,undefined   ASan + UBSan for every target (g++ is fine)
#   SCALES_SANITIZE=thread              TSan for every target
#   SCALES_FUZZ=ON                      clang only: the libFuzzer targets of
#                                       tests/fuzz and the engine library they
#                                       link, with -fsanitize=fuzzer,address,undefined
#
# Every report is fatal (-fno-sanitize-recover=all), so a test or a fuzz run
# fails on the first one.
set(SCALES_SANITIZE "" CACHE STRING "Sanitizers for every target: address,undefined | thread | empty (none)")
option(SCALES_FUZZ "Build only the libFuzzer targets of tests/fuzz (clang)" OFF)

if(SCALES_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SCALES_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  if(NOT SCALES_SANITIZE)
    set(SCALES_SANITIZE "address,undefined")
  endif()
  # The library code gets the coverage instrumentation; the fuzz executables
  # link libFuzzer's main (tests/fuzz/CMakeLists.txt).
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

if(SCALES_SANITIZE)
  add_compile_options(-fsanitize=${SCALES_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${SCALES_SANITIZE})
endif()
