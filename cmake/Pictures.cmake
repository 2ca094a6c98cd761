# `cmake --build build --target pictures`: runs every shipped config of the
# paper's results and renders its output with `scales render` (OSMesa) into
# configs/pictures/NAME.png, the pictures the README shows. The meshes go to
# build/pictures/. Not part of `all`: it takes about a minute.
set(SCALES_PICTURES
  "fish|--up x --view 90,15 --width 1200 --height 700 --color-by proxy"
  "bent_cylinder|--view 30,20 --width 1000 --height 750"
  "sphere_ring|--view 20,20 --width 800 --height 600"
  "lizard|--view 160,40 --zoom 2.5 --look-at 350,150,0 --color-by proxy --width 1200 --height 500"
  "forehead|--view 180,15 --zoom 2.2 --look-at 0,0.6,-0.5 --width 900 --height 800"
  "saddle|--up z --view 30,35 --width 900 --height 700"
  "graded_lizard|--view 0,0 --width 1400 --height 400"
  "two_strokes|--view 45,20 --width 800 --height 700"
  "snake|--view 0,60 --width 1000 --height 800")

set(picture_commands)
foreach(entry ${SCALES_PICTURES})
  string(REPLACE "|" ";" parts "${entry}")
  list(GET parts 0 name)
  list(GET parts 1 view)
  separate_arguments(view_args UNIX_COMMAND "${view}")
  set(mesh ${PROJECT_BINARY_DIR}/pictures/${name}.ply)
  list(APPEND picture_commands
    COMMAND $<TARGET_FILE:scales> run ${PROJECT_SOURCE_DIR}/configs/${name}.yaml -o ${mesh} -q
    COMMAND $<TARGET_FILE:scales> render ${mesh} -o ${PROJECT_SOURCE_DIR}/configs/pictures/${name}.png ${view_args})
endforeach()
add_custom_target(pictures
  COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/pictures ${PROJECT_SOURCE_DIR}/configs/pictures
  ${picture_commands}
  DEPENDS scales
  COMMENT "Rendering configs/pictures/*.png"
  VERBATIM)
