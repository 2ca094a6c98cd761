# stages/barrier: the global stages of section 3 (each needs the whole surface).
# stages/region:  the per-region stages of section 4 (flatten, fit, cut, stitch, deform).
file(GLOB SCALES_BARRIER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/barrier/*.cpp)
file(GLOB SCALES_REGION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/region/*.cpp)

add_library(scales_barrier STATIC ${SCALES_BARRIER_SOURCES} ${PROJECT_SOURCE_DIR}/engine/core/mesh.h)
target_link_libraries(scales_barrier PUBLIC scales_engine PRIVATE CGAL::CGAL)
scales_warnings(scales_barrier)

add_library(scales_region STATIC ${SCALES_REGION_SOURCES} ${PROJECT_SOURCE_DIR}/engine/core/mesh.h)
target_link_libraries(scales_region PUBLIC scales_engine PRIVATE CGAL::CGAL)
scales_warnings(scales_region)
# The shell map's mean value coordinates run for every point of every scale:
# deform.cpp uses no CGAL number type, so it can do without CGAL's
# -frounding-math, and with -fno-math-errno its square roots vectorize.
set_source_files_properties(region/deform.cpp PROPERTIES COMPILE_OPTIONS "-fno-rounding-math;-fno-math-errno")
