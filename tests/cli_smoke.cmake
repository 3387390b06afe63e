# CLI smoke test (ctest): bad input gives a clear error and exit code 2; optimize reaches its target.
execute_process(COMMAND ${MOEPS} optimize --dim 0 RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
if(NOT rc EQUAL 2 OR NOT err MATCHES "--dim: Value 0 not in range")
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
if(NOT rc EQUAL 0 OR NOT out MATCHES "Usage: moeps train")
  message(FATAL_ERROR "moeps train --help: expected the usage and exit 0, got rc=${rc}: ${out}${err}")
endif()
# -h and --help for every command and subcommand: its own options, exit 0, on stdout.
foreach(cmd "train" "eval" "replay" "curves" "report" "optimize" "demo" "validate" "backends" "bench" "bench duals"
        "bench step"
        "bench nets" "bench projection" "bench reacher-optimum" "bench rollouts")
  separate_arguments(words UNIX_COMMAND "${cmd}")
  foreach(flag -h --help)
    execute_process(COMMAND ${MOEPS} ${words} ${flag} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
    if(NOT rc EQUAL 0 OR NOT out MATCHES "Usage: moeps ${cmd}" OR NOT out MATCHES "exit codes: 0 success")
      message(FATAL_ERROR "moeps ${cmd} ${flag}: expected its usage and exit 0, got rc=${rc}: ${out}${err}")
    endif()
  endforeach()
endforeach()
# bench nets runs (one repeat), checks its gradients against plain Eigen (exit 0) and names the four sizes
# (when the benchmarks are built in: BENCH is MOEPS_BUILD_BENCH; unset means built).
if(NOT DEFINED BENCH OR BENCH)
  execute_process(COMMAND ${MOEPS} bench nets --repeats 1 RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR NOT out MATCHES "expert 5-64-64-30 N=50" OR NOT out MATCHES "expert 5-128-128-23 N=50"
     OR NOT out MATCHES "critic 5-8-8-1 N=50" OR NOT out MATCHES "energy 5-16-16-1 N=5000")
    message(FATAL_ERROR "moeps bench nets --repeats 1: expected exit 0 and the four sizes, got rc=${rc}: ${out}${err}")
  endif()
endif()
# bench projection runs (one repeat): every solver lands on the bound (exit 0) at the four sizes.
if(NOT DEFINED BENCH OR BENCH)
  execute_process(COMMAND ${MOEPS} bench projection --repeats 1 RESULT_VARIABLE rc OUTPUT_VARIABLE out
                  ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR NOT out MATCHES "full d=23 eps=0.005" OR NOT out MATCHES "diag d=30 eps=0.001"
     OR NOT out MATCHES "full d=50 eps=0.005" OR out MATCHES "OFF THE BOUND")
    message(FATAL_ERROR "moeps bench projection --repeats 1: expected exit 0 and the sizes, got rc=${rc}: ${out}${err}")
  endif()
endif()
# train's help names every task the registry knows (taken from the unknown-task message) and every method, in
# --task's and --method's texts and in the subcommand's own line of `moeps --help`.
execute_process(COMMAND ${MOEPS} train --out unused --task nosuch RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
if(NOT rc EQUAL 2 OR NOT err MATCHES "unknown task \\(known tasks: ([^)\n]+)\\)")
  message(FATAL_ERROR "moeps train --task nosuch: expected exit 2 listing the known tasks (and no suggestion), "
                      "got rc=${rc}: ${err}")
endif()
string(REPLACE ", " ";" known_tasks "${CMAKE_MATCH_1}")
# A misspelt task is answered with the nearest known one.
execute_process(COMMAND ${MOEPS} train --out unused --task beerpon RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
if(NOT rc EQUAL 2 OR NOT err MATCHES "'beerpon': unknown task; did you mean 'beerpong'\\?")
  message(FATAL_ERROR "moeps train --task beerpon: expected exit 2 naming beerpong, got rc=${rc}: ${err}")
endif()
list(LENGTH known_tasks n_tasks)
if(n_tasks LESS 5)
  message(FATAL_ERROR "the unknown-task message lists ${n_tasks} tasks: ${err}")
endif()
execute_process(COMMAND ${MOEPS} train --help OUTPUT_VARIABLE train_help)
string(REGEX REPLACE "[ \n]+" " " train_help "${train_help}")
string(REGEX MATCH "--task TEXT[^\n]*--method" task_text "${train_help}")
foreach(task IN LISTS known_tasks)
  string(STRIP "${task}" task)
  string(REGEX REPLACE "([.+*?^$()])" "\\\\\\1" task_re "${task}")
  if(NOT task_text MATCHES "[ (]${task_re}[,;)]")
    message(FATAL_ERROR "moeps train --help: --task does not name the task '${task}': ${task_text}")
  endif()
endforeach()
execute_process(COMMAND ${MOEPS} --help OUTPUT_VARIABLE top_help)
string(REGEX MATCH "train  +[^\n]+" train_line "${top_help}")
foreach(method svsl diskill bbrl hireps ladips)
  if(NOT train_help MATCHES "[ (]${method} \\(")
    message(FATAL_ERROR "moeps train --help: --method does not describe '${method}': ${train_help}")
  endif()
endforeach()
foreach(name SVSL Di-SkilL BBRL HiREPS LaDiPS)
  if(NOT train_line MATCHES "${name}")
    message(FATAL_ERROR "moeps --help: the train line does not name ${name}: ${train_line}")
  endif()
endforeach()
execute_process(COMMAND ${MOEPS} eval --help RESULT_VARIABLE rc OUTPUT_VARIABLE out)
if(NOT out MATCHES "--grid" OR NOT out MATCHES "--draws")
  message(FATAL_ERROR "moeps eval --help does not list its options: ${out}")
endif()
# --key=value is accepted like --key value.
execute_process(COMMAND ${MOEPS} optimize --function=sphere --dim=3 --budget=20000 RESULT_VARIABLE rc OUTPUT_VARIABLE out
                ERROR_QUIET)
if(NOT rc EQUAL 0 OR NOT out MATCHES "target value reached")
  message(FATAL_ERROR "optimize with --key=value: rc=${rc}: ${out}")
endif()
# Pictures without a shell: a path with quotes, spaces and a command substitution runs nothing and still gets
# its pictures (gnuplot quoting of the path).
if(DEFINED WORK)
  file(REMOVE_RECURSE ${WORK})
  file(MAKE_DIRECTORY ${WORK})
  execute_process(COMMAND ${MOEPS} optimize --function sphere --dim 3 --budget 20000
                  "--out=${WORK}/a'$(touch ${WORK}/INJECTED)'b \"q\" c" RESULT_VARIABLE rc OUTPUT_VARIABLE out
                  ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR EXISTS ${WORK}/INJECTED)
    message(FATAL_ERROR "optimize --out with quotes: rc=${rc}, injected: ${out}${err}")
  endif()
  find_program(GNUPLOT gnuplot)
  if(GNUPLOT AND NOT EXISTS "${WORK}/a'$(touch ${WORK}/INJECTED)'b \"q\" c/convergence.png")
    message(FATAL_ERROR "optimize --out with quotes: no picture: ${out}${err}")
  endif()
endif()
