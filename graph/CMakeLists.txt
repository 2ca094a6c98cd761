# graph/: the flow graph, its node wrappers, the assembler, and the command line.
file(GLOB SCALES_GRAPH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM SCALES_GRAPH_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(scales_graph STATIC ${SCALES_GRAPH_SOURCES} ${PROJECT_SOURCE_DIR}/engine/core/mesh.h)
target_link_libraries(scales_graph PUBLIC scales_barrier scales_region scales_engine PRIVATE CGAL::CGAL)
scales_warnings(scales_graph)

add_executable(scales main.cpp)
target_link_libraries(scales PRIVATE scales_graph scales_render CLI11::CLI11)
set_target_properties(scales PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
scales_warnings(scales)
