# Google Benchmark binaries: one per perf/bench_*.cpp. Speed targets live here,
# never in the test suite.
find_package(benchmark REQUIRED)
file(GLOB SCALES_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${SCALES_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE scales_graph benchmark::benchmark yaml-cpp)
  target_compile_definitions(${name} PRIVATE SCALES_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             SCALES_BINARY="$<TARGET_FILE:scales>")
  add_dependencies(${name} scales)  # bench_pipeline's whole job runs the binary itself
  scales_warnings(${name})
endforeach()
