# ctest cli_kill9: a small `moeps train` killed with SIGKILL at several moments (before its first checkpoint,
# at several points of the training, inside a checkpoint write, with a log line torn inside its iteration number,
# during the final evaluation), each time continued with --resume (every other time with --threads 2; or started
# again when no checkpoint exists yet), until it finishes: model.txt, steps.log, metrics.csv (apart from its
# wall-clock seconds column) and config.txt (apart from threads) must equal an uninterrupted run's byte for byte,
# and no *.tmp file may be left.
# -DMOEPS=<moeps> -DWORK=<scratch directory>. Needs /bin/sh and Linux's /proc (the kills are driven by a shell).
include(${CMAKE_CURRENT_LIST_DIR}/script_util.cmake)
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})
set(args train --set preset=planar-reacher-small --set components=4 --seed 5 --checkpoint-every 7 --quiet
    --no-pictures)
execute_process(COMMAND ${MOEPS} ${args} --out ${WORK}/full RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "uninterrupted train failed (rc=${rc}): ${err}")
endif()
file(SIZE ${WORK}/full/metrics.csv full_size)

# One session: start moeps in the background, wait for the moment (mode `now`: none; `size`: metrics.csv has at least ARG
# bytes; `file`: DIR/ARG exists; `paused`: the write hook says it paused), SIGKILL it, print its exit code.
# A session that ends by itself before the moment prints its own exit code.
file(WRITE ${WORK}/session.sh [=[
mode=$1; arg=$2; dir=$3; log=$4; shift 4
"$@" >"$log" 2>&1 &
pid=$!
alive() { [ -r /proc/$pid/stat ] && ! grep -q '^[0-9]* (.*) Z' /proc/$pid/stat 2>/dev/null; }
n=0
while [ "$mode" != now ] && alive && [ $n -lt 30000 ]; do
  case $mode in
    size) if [ -f "$dir/metrics.csv" ] && [ "$(wc -c < "$dir/metrics.csv")" -ge "$arg" ]; then break; fi ;;
    file) if [ -e "$dir/$arg" ]; then break; fi ;;
    paused) if grep -q 'MOEPS_TEST_PAUSE_WRITE: paused' "$log"; then break; fi ;;
  esac
  n=$((n + 1))
  sleep 0.002
done
kill -9 $pid 2>/dev/null
wait $pid
echo "rc=$?"
]=])

# The checkpoint's iteration counter (-1 if there is none).
function(checkpoint_iteration dir out)
  set(it -1)
  if(EXISTS ${dir}/checkpoint.txt)
    file(STRINGS ${dir}/checkpoint.txt line REGEX "^iteration [0-9]+$" LIMIT_COUNT 1)
    if(line MATCHES "^iteration ([0-9]+)$")
      set(it ${CMAKE_MATCH_1})
    endif()
  endif()
  set(${out} ${it} PARENT_SCOPE)
endfunction()

# Leaves the log as a kill inside the first byte of the next line would: complete lines up to iteration `it`,
# then the first digit of iteration it + 1 (which reads as an iteration <= it). Drops what came after.
function(tear_log file it has_header)
  file(STRINGS ${file} lines)
  set(text "")
  set(first ${has_header})
  foreach(l IN LISTS lines)
    if(first)
      string(APPEND text "${l}\n")
      set(first FALSE)
    elseif(l MATCHES "^([0-9]+)[, ]" AND CMAKE_MATCH_1 LESS_EQUAL it)
      string(APPEND text "${l}\n")
    endif()
  endforeach()
  math(EXPR next "${it} + 1")
  string(SUBSTRING ${next} 0 1 digit)
  file(WRITE ${file} "${text}${digit}")
endfunction()

set(dir ${WORK}/cut)
set(killed 0)
set(report "")
set(session 0)
# The moments, in order: now (at once, before the first checkpoint), start (as soon as metrics.csv exists), size:<fraction of the final metrics.csv in percent>, paused (inside a checkpoint write),
# tear (a kill, then the logs torn inside an iteration number), model (model.txt written, evaluation running).
foreach(moment now start size:3 size:15 paused size:30 tear size:50 size:70 paused size:90 model)
  math(EXPR session "${session} + 1")
  set(cmd ${MOEPS} ${args} --out ${dir})
  if(EXISTS ${dir}/checkpoint.txt)
    set(cmd ${MOEPS} train --out ${dir} --resume --quiet --no-pictures)
    math(EXPR odd "${session} % 2")
    if(odd)  # every other resumed session with two threads (results do not depend on them)
      list(APPEND cmd --threads 2)
    endif()
  endif()
  set(env "")
  if(moment STREQUAL "now")
    set(how now x)
  elseif(moment STREQUAL "start")
    set(how size 0)  # as soon as metrics.csv exists
  elseif(moment MATCHES "^size:([0-9]+)$")
    math(EXPR bytes "${full_size} * ${CMAKE_MATCH_1} / 100")
    set(how size ${bytes})
  elseif(moment STREQUAL "tear")
    math(EXPR bytes "${full_size} * 40 / 100")
    set(how size ${bytes})
  elseif(moment STREQUAL "paused")
    set(how paused x)
    set(env ${CMAKE_COMMAND} -E env MOEPS_TEST_PAUSE_WRITE=checkpoint.txt)
  elseif(moment STREQUAL "model")
    set(how file model.txt)
  endif()
  checkpoint_iteration(${dir} before)
  execute_process(COMMAND ${env} sh ${WORK}/session.sh ${how} ${dir} ${WORK}/session${session}.log ${cmd}
                  OUTPUT_VARIABLE out OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE src)
  set(log "")
  if(EXISTS ${WORK}/session${session}.log)  # a kill at once may come before the shell opened it
    file(READ ${WORK}/session${session}.log log)
  endif()
  if(NOT out MATCHES "rc=([0-9]+)")
    message(FATAL_ERROR "session ${session} (${moment}): the driver failed (${src}): ${out}")
  endif()
  set(rc ${CMAKE_MATCH_1})
  checkpoint_iteration(${dir} after)
  if(rc EQUAL 137)
    math(EXPR killed "${killed} + 1")
  elseif(NOT rc EQUAL 0)
    message(FATAL_ERROR "session ${session} (${moment}) failed by itself (rc=${rc}): ${log}")
  endif()
  if(moment STREQUAL "paused")
    if(NOT rc EQUAL 137 OR NOT log MATCHES "paused inside the write of [^\n]*checkpoint.txt.tmp"
       OR NOT EXISTS ${dir}/checkpoint.txt.tmp)
      message(FATAL_ERROR "session ${session}: not killed inside a checkpoint write (rc=${rc}): ${log}")
    endif()
    file(SIZE ${dir}/checkpoint.txt.tmp half)
    set(moment "paused (checkpoint.txt.tmp: ${half} bytes)")
  endif()
  if(moment STREQUAL "tear")
    if(after LESS 0)
      message(FATAL_ERROR "session ${session}: no checkpoint to tear the logs against")
    endif()
    tear_log(${dir}/metrics.csv ${after} TRUE)
    tear_log(${dir}/steps.log ${after} FALSE)
  endif()
  string(APPEND report "  session ${session}: ${moment}, rc ${rc}, checkpoint ${before} -> ${after}\n")
  if(rc EQUAL 0)
    break()
  endif()
endforeach()
# Resume until done.
foreach(attempt RANGE 1 5)
  if(EXISTS ${dir}/model.txt AND rc EQUAL 0)
    break()
  endif()
  set(cmd ${MOEPS} ${args} --out ${dir})
  if(EXISTS ${dir}/checkpoint.txt)
    set(cmd ${MOEPS} train --out ${dir} --resume --quiet --no-pictures)
  endif()
  execute_process(COMMAND ${cmd} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "final resume failed (rc=${rc}): ${out} ${err}")
  endif()
  string(APPEND report "  final resume: rc ${rc}\n")
endforeach()
message(STATUS "kill -9 sessions (${killed} killed):\n${report}")
if(killed LESS 6)
  message(FATAL_ERROR "only ${killed} sessions were killed (at least 6 wanted); the run may be too fast here")
endif()
moeps_require_same_file(${WORK}/full/model.txt ${dir}/model.txt "model.txt after the kills")
moeps_require_same_file(${WORK}/full/steps.log ${dir}/steps.log "steps.log after the kills")
# config.txt: the same apart from the thread count, which the resumes changed.
file(STRINGS ${WORK}/full/config.txt ca)
file(STRINGS ${dir}/config.txt cb)
list(FILTER cb EXCLUDE REGEX "^threads = ")
list(FILTER ca EXCLUDE REGEX "^threads = ")
if(NOT ca STREQUAL cb)
  message(FATAL_ERROR "config.txt after the kills differs from the uninterrupted run's (beyond threads)")
endif()
moeps_require_same_csv_but_seconds(${WORK}/full/metrics.csv ${dir}/metrics.csv "metrics.csv after the kills")
file(GLOB tmp ${dir}/*.tmp)
if(tmp)
  message(FATAL_ERROR "files left behind after the run finished: ${tmp}")
endif()
message(STATUS "killed ${killed} times, resumed: model.txt, steps.log, metrics.csv (but seconds), config.txt (but threads) "
               "identical to the uninterrupted run")
