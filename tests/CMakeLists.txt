# One GoogleTest executable per tests/test_*.cpp; helpers.h holds shared fixtures.
# CLI tests run build/scales (SCALES_BINARY): build all targets before ctest.
find_package(GTest REQUIRED)
include(GoogleTest)
file(GLOB SCALES_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${SCALES_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE scales_graph GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    SCALES_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SCALES_BINARY="$<TARGET_FILE:scales>")
  scales_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endforeach()
# test_render reads the PNGs back with libpng and calls the renderer directly.
if(TARGET test_render)
  target_link_libraries(test_render PRIVATE scales_render PNG::PNG)
endif()
# test_gltf reads the written files back with Debian's tinygltf (libtinygltf-dev).
if(TARGET test_gltf)
  find_package(TinyGLTF CONFIG REQUIRED)
  target_link_libraries(test_gltf PRIVATE TinyGLTF::TinyGLTF)
endif()
# test_config_schema reads the JSON Schema back with yaml-cpp (JSON is YAML).
if(TARGET test_config_schema)
  target_link_libraries(test_config_schema PRIVATE yaml-cpp)
endif()
# The include rules between engine/, stages/ and graph/ (cmake/CheckLayering.cmake).
add_test(NAME Layering COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/cmake/CheckLayering.cmake)
# A sharded job on a real Slurm cluster of one node, which the test starts and
# stops (tests/slurm/sharded_run.sh): prepare, an sbatch array of grow, merge,
# compared with run. SKIPPED (exit 77) where Slurm or munge cannot start.
add_test(NAME SlurmShardedRun
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/sharded_run.sh $<TARGET_FILE:scales>
                 ${PROJECT_SOURCE_DIR}/configs/snake.yaml 4)
set_tests_properties(SlurmShardedRun PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)
