# engine/: what every stage and the graph share, one folder a concern:
#   core/     the plain types handed from stage to stage, errors, small geometry
#   mesh/     mesh building, topology, validation, subdivision, surface queries
#   io/       mesh readers and writers, inspection dumps
#   config/   the YAML run configuration and the sizing expressions
#   proxies/  proxy models: loading, checks, the built-in proxies and shapes
#   system/   the process: the allocator re-exec, signals, jobs side by side
#   render/   off-screen pictures of meshes (its own library)
file(GLOB SCALES_ENGINE_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/mesh/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/io/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/config/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/proxies/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/system/*.cpp)
add_library(scales_engine STATIC ${SCALES_ENGINE_SOURCES})
target_include_directories(scales_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(scales_engine PUBLIC SCALES_VERSION="${PROJECT_VERSION}" _USE_MATH_DEFINES)
target_link_libraries(scales_engine
  PUBLIC OpenMeshCore OpenMeshTools Eigen3::Eigen TBB::tbb spdlog::spdlog
  PRIVATE CGAL::CGAL yaml-cpp)
scales_warnings(scales_engine)

# Pictures of meshes (OSMesa, libpng): `scales render`. OSMesa's headers only:
# render.cpp opens the library when it draws (dlopen), so that Mesa's LLVM is
# not loaded at every start of `scales`.
add_library(scales_render STATIC ${CMAKE_CURRENT_SOURCE_DIR}/render/render.cpp)
target_include_directories(scales_render PRIVATE
  $<TARGET_PROPERTY:PkgConfig::OSMESA,INTERFACE_INCLUDE_DIRECTORIES>)
target_link_libraries(scales_render PUBLIC scales_engine PRIVATE PNG::PNG TBB::tbb ${CMAKE_DL_LIBS})
scales_warnings(scales_render)
