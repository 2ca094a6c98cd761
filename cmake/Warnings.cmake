# Warnings for the project's own targets (not for the libraries' headers,
# which are included as SYSTEM by their imported targets).
function(scales_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wno-unused-parameter)
endfunction()
