# CLI smoke test (ctest): bad input gives a clear error and exit code 2; optimize reaches its target.
execute_process(COMMAND ${MOEPS} optimize --dim 0 RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
if(NOT rc EQUAL 2 OR NOT err MATCHES "--dim = 0")
  message(FATAL_ERROR "expected exit 2 and a message naming --dim, got rc=${rc}: ${err}")
endif()
execute_process(COMMAND ${MOEPS} optimize --bogus 1 RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
if(NOT rc EQUAL 2 OR NOT err MATCHES "--bogus")
  message(FATAL_ERROR "expected exit 2 naming --bogus, got rc=${rc}: ${err}")
endif()
execute_process(COMMAND ${MOEPS} optimize --function sphere --dim 5 --target 1e-8 --budget 30000
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_QUIET)
if(NOT rc EQUAL 0 OR NOT out MATCHES "target value reached")
  message(FATAL_ERROR "optimize on the 5-D sphere did not reach 1e-8: rc=${rc}: ${out}")
endif()
# `--help` after any command prints the usage and exits 0 (not "unknown option").
execute_process(COMMAND ${MOEPS} train --help RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out MATCHES "usage: moeps")
  message(FATAL_ERROR "moeps train --help: expected the usage and exit 0, got rc=${rc}: ${out}${err}")
endif()
