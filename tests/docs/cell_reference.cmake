# ctest driver: docs/cell.md holds what `binpick cell --reference` prints (the schemas of the
# algorithms' parameters), between its markers. Variables: BINPICK, SOURCE_DIR.
execute_process(COMMAND ${BINPICK} cell --reference OUTPUT_VARIABLE reference RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "binpick cell --reference failed: ${rc}")
endif()
file(READ ${SOURCE_DIR}/docs/cell.md page)
string(FIND "${page}" "<!-- binpick cell --reference -->\n${reference}<!-- end of binpick cell --reference -->" at)
if(at EQUAL -1)
  message(FATAL_ERROR "docs/cell.md does not hold what `binpick cell --reference` prints: paste its output between the markers")
endif()
