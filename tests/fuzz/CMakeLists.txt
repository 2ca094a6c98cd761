# libFuzzer targets (SCALES_FUZZ=ON, clang; cmake/Sanitizers.cmake): one
# executable per tests/fuzz/fuzz_*.cpp, linked with libFuzzer's main and the
# engine library, which is built with -fsanitize=fuzzer-no-link,address,undefined.
# .ci/fuzz runs each for a bounded time on its seed corpus (tests/fuzz/corpus).
file(GLOB SCALES_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(src ${SCALES_FUZZ_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE scales_engine)
  target_compile_definitions(${name} PRIVATE SCALES_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  scales_warnings(${name})
endforeach()
