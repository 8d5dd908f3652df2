# One place that sets the project's warnings on a target.
function(fcgrasp_set_warnings target)
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow)
endfunction()
