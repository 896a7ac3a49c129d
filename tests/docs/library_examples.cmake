# ctest driver: docs/library.md holds each program of examples/ as its file does, so that
# what the tests build and run is what the page shows. Variable: SOURCE_DIR.
file(READ ${SOURCE_DIR}/docs/library.md readme)
foreach(example picker_step.cpp picker_step.py)
  file(READ ${SOURCE_DIR}/examples/${example} text)
  string(FIND "${readme}" "${text}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "docs/library.md does not hold examples/${example} as the file has it: copy the file into its code block")
  endif()
endforeach()
