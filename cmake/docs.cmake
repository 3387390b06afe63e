# cmake --build build --target docs: Doxygen HTML (build/docs/html/index.html) from the public headers (the ones
# installed) and docs/mainpage.md. Warnings are printed, not errors.
set(MOEPS_DOXYGEN_INPUT "${PROJECT_SOURCE_DIR}/docs/mainpage.md")
foreach(h ${MOEPS_PUBLIC_HEADERS})
  string(APPEND MOEPS_DOXYGEN_INPUT " \\\n    ${PROJECT_SOURCE_DIR}/${h}")
endforeach()
configure_file(${PROJECT_SOURCE_DIR}/docs/Doxyfile.in ${PROJECT_BINARY_DIR}/docs/Doxyfile @ONLY)
add_custom_target(docs
  COMMAND ${DOXYGEN_EXECUTABLE} ${PROJECT_BINARY_DIR}/docs/Doxyfile
  WORKING_DIRECTORY ${PROJECT_BINARY_DIR}/docs
  COMMENT "Doxygen: ${PROJECT_BINARY_DIR}/docs/html/index.html"
  VERBATIM)
