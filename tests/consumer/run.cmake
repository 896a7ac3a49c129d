# ctest driver: install binpick into a fresh prefix, then configure, build and run the
# consumer projects against that install tree (the core and sim components; the io
# component alone). Variables: BUILD_DIR, SOURCE_DIR, WORK_DIR.
file(REMOVE_RECURSE ${WORK_DIR})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${WORK_DIR}/prefix
                RESULT_VARIABLE rc OUTPUT_QUIET)
if(rc)
  message(FATAL_ERROR "install failed: ${rc}")
endif()
function(build_and_run source build program)
  execute_process(COMMAND ${CMAKE_COMMAND} -S ${source} -B ${build} -DCMAKE_BUILD_TYPE=Release
                          -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix RESULT_VARIABLE rc)
  if(rc)
    message(FATAL_ERROR "configuring ${source} failed: ${rc}")
  endif()
  execute_process(COMMAND ${CMAKE_COMMAND} --build ${build} RESULT_VARIABLE rc)
  if(rc)
    message(FATAL_ERROR "building ${source} failed: ${rc}")
  endif()
  execute_process(COMMAND ${build}/${program} ${WORK_DIR}/prefix/share/binpick RESULT_VARIABLE rc)
  if(rc)
    message(FATAL_ERROR "${program} failed: ${rc}")
  endif()
endfunction()
build_and_run(${SOURCE_DIR} ${WORK_DIR}/build consumer)
execute_process(COMMAND ${WORK_DIR}/build/picker_step ${WORK_DIR}/prefix/share/binpick ${WORK_DIR}/state
                RESULT_VARIABLE rc OUTPUT_VARIABLE out)
message(STATUS "picker_step:\n${out}")
if(rc OR NOT out MATCHES "step 0: [1-9][0-9]* objects; grasp object" OR NOT out MATCHES "step 3: ")
  message(FATAL_ERROR "README's C++ example (examples/picker_step.cpp) failed: ${rc}")
endif()
build_and_run(${SOURCE_DIR}/io_only ${WORK_DIR}/io_only io_consumer)
