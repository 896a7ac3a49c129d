# binpick_set_warnings(target): the project's warning flags, PRIVATE so consumers never see them.
function(binpick_set_warnings target)
  target_compile_options(${target} PRIVATE
    $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wconversion -Wno-sign-conversion>
    $<$<CXX_COMPILER_ID:MSVC>:/W4>)
endfunction()
