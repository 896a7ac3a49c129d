# binpick's Python package: build/python/binpick holds the modules (_binpick, _binpick_eval) beside the
# package's __init__.py, so PYTHONPATH=build/python imports it from the build tree.
pybind11_add_module(binpick_python MODULE NO_EXTRAS binpick_module.cpp)  # NO_EXTRAS: no LTO
set_target_properties(binpick_python PROPERTIES OUTPUT_NAME _binpick LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/binpick)
target_link_libraries(binpick_python PRIVATE binpick::binpick binpick::sim)
binpick_set_warnings(binpick_python)
# binpick.evaluate, loaded at its first call (it links PCL's recognition, io and VTK).
pybind11_add_module(binpick_python_eval MODULE NO_EXTRAS binpick_eval_module.cpp)
set_target_properties(binpick_python_eval PROPERTIES OUTPUT_NAME _binpick_eval LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/binpick)
target_link_libraries(binpick_python_eval PRIVATE binpick::eval)
binpick_set_warnings(binpick_python_eval)
add_dependencies(binpick_python binpick_python_eval)
add_custom_command(TARGET binpick_python POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/binpick/__init__.py
          ${PROJECT_BINARY_DIR}/python/binpick/__init__.py)

set(BINPICK_PYTHON_INSTALL_DIR "${CMAKE_INSTALL_LIBDIR}/python3/dist-packages" CACHE PATH
    "where `cmake --install` puts the binpick package (Debian's layout by default)")
install(TARGETS binpick_python binpick_python_eval LIBRARY DESTINATION ${BINPICK_PYTHON_INSTALL_DIR}/binpick)
install(FILES binpick/__init__.py DESTINATION ${BINPICK_PYTHON_INSTALL_DIR}/binpick)

if(BINPICK_BUILD_TESTS)
  add_test(NAME Python.pytest
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(Python.pytest PROPERTIES TIMEOUT 900 ENVIRONMENT
    "PYTHONPATH=${PROJECT_BINARY_DIR}/python;BINPICK_SOURCE_DIR=${PROJECT_SOURCE_DIR};BINPICK_CLI=$<TARGET_FILE:binpick_cli>")
  # README's example, as written there (it draws its picture only where matplotlib is installed).
  add_test(NAME Python.ExampleRunsAsWritten
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/examples/step_demo.py ${CMAKE_CURRENT_BINARY_DIR}/detections.png)
  set_tests_properties(Python.ExampleRunsAsWritten PROPERTIES TIMEOUT 300 ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python"
                       PASS_REGULAR_EXPRESSION "step 0: [1-9][0-9]* detections")
  # README's loop example, from its own file, on a fresh state.
  add_test(NAME Python.LoopExampleRunsAsWritten
           COMMAND sh -c "rm -rf \"$1\" && exec \"$0\" \"$2\" \"$3\" \"$1\"" ${Python3_EXECUTABLE}
                   ${CMAKE_CURRENT_BINARY_DIR}/example_state ${PROJECT_SOURCE_DIR}/examples/picker_step.py ${PROJECT_SOURCE_DIR}/data)
  set_tests_properties(Python.LoopExampleRunsAsWritten PROPERTIES TIMEOUT 300 ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python"
                       PASS_REGULAR_EXPRESSION "step 0: [1-9][0-9]* objects; grasp object.*step 3: ")
endif()
