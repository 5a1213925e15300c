# Shows that check_truth_isolation.cmake refuses each kind of breach: on a copy of the
# sources, one breach at a time, the check must fail with the message naming it; on the copy
# as it is, it must pass (so that a failure is the breach's, not the copy's).
file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}")
file(COPY "${SOURCE_DIR}/cmake" "${SOURCE_DIR}/calib" "${SOURCE_DIR}/firmware" DESTINATION "${WORK_DIR}")
set(check "${SOURCE_DIR}/tests/layers/check_truth_isolation.cmake")

function(run_check out_result out_err)
  execute_process(COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${WORK_DIR} -P "${check}"
                  RESULT_VARIABLE result OUTPUT_VARIABLE out ERROR_VARIABLE err)
  # CMake wraps its messages: one space for every run of blanks, to match them whole.
  string(REGEX REPLACE "[ \t\r\n]+" " " text "${out}${err}")
  set(${out_result} ${result} PARENT_SCOPE)
  set(${out_err} "${text}" PARENT_SCOPE)
endfunction()

run_check(result err)
if(NOT result EQUAL 0)
  message(FATAL_ERROR "the check fails on an unchanged copy of the sources:\n${err}")
endif()

# breach(<name> <file> <text> <expected message regex>): writes <text> into <file> of the
# copy, runs the check, expects it to fail with the message, and takes the breach back.
function(breach name file text expected)
  set(path "${WORK_DIR}/${file}")
  set(saved)
  if(EXISTS "${path}")
    file(READ "${path}" saved)
  endif()
  file(WRITE "${path}" "${saved}${text}")
  run_check(result err)
  if(saved)
    file(WRITE "${path}" "${saved}")
  else()
    file(REMOVE "${path}")
  endif()
  if(result EQUAL 0)
    message(FATAL_ERROR "${name}: the check passed")
  endif()
  if(NOT err MATCHES "${expected}")
    message(FATAL_ERROR "${name}: the check failed for another reason:\n${err}")
  endif()
  message(STATUS "${name}: refused")
endfunction()

breach("the patient includes the rig" firmware/patient/src/breach.cpp "#include \"touchshell/sim/rig.h\"\n"
       "firmware/patient/src/breach.cpp includes a simulator or evaluation header")
breach("rendering includes an evaluation header" firmware/render/src/breach.cpp "#include <touchshell/eval/touch_eval.h>\n"
       "firmware/render/src/breach.cpp includes a simulator or evaluation header")
breach("the daemon's training asks the rig for the truth" firmware/app/training.cpp "\nconst auto& t = rig->truth();\n"
       "firmware/app/training.cpp asks for the simulator's truth")
breach("the web includes the truth" firmware/web/src/breach.cpp "#include \"touchshell/sim/truth.h\"\n"
       "firmware/web/src/breach.cpp includes the truth or an evaluation header")
breach("the patient layer may link sim" cmake/TouchshellLayers.cmake "\nset(TOUCHSHELL_LAYER_USES_patient \"core;devices;render;sim\")\n"
       "layer patient may use sim")
breach("the app layer may link eval" cmake/TouchshellLayers.cmake "\nlist(APPEND TOUCHSHELL_LAYER_USES_app eval)\n"
       "layer app may use eval")
message(STATUS "every breach was refused")
