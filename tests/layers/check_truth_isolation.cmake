# The simulator's ground truth must be unreachable from everything that earns its answers
# from images: calibration, sensing, the patient, rendering, and the daemon's training path.
#  1. the layer table does not let calib, sense, patient or render link sim or eval (the
#     only code that reads the truth), nor app link eval, so touchshell_library() refuses
#     such a link at configure time;
#  2. no source under calib/, firmware/sense, firmware/patient or firmware/render includes a
#     simulator or evaluation header (their include paths do not contain them either, so
#     such an include could not compile);
#  3. nor does the code that runs a calibration for the CLI and the daemon: the calibrate
#     commands and the daemon's calibration run. They reach devices through DeviceSet and
#     the board file, the same on every board; the sim rig is made only where devices are
#     opened (firmware/cli/board_devices.cpp, the daemon's BoardDevices);
#  4. the app layer (the daemon, training, the web and the store) may hold a sim board's rig
#     as its device set and play the sim finger's scenarios, but never asks it for the truth
#     (no truth() call, no sim/truth.h) and includes no evaluation header.
# tests/layers/check_truth_isolation_refuses.cmake shows that each rule refuses a breach.
cmake_policy(SET CMP0057 NEW)  # IN_LIST in script mode
include("${SOURCE_DIR}/cmake/TouchshellLayers.cmake")
foreach(layer calib sense patient render)
  foreach(forbidden sim eval)
    if(forbidden IN_LIST TOUCHSHELL_LAYER_USES_${layer})
      message(FATAL_ERROR "layer ${layer} may use ${forbidden}: the truth would be reachable")
    endif()
  endforeach()
endforeach()
if(eval IN_LIST TOUCHSHELL_LAYER_USES_app)
  message(FATAL_ERROR "layer app may use eval: the truth would be reachable from the daemon")
endif()

# Every source under the folders, or a fatal error when there is none (a broken glob).
function(sources_under out)
  set(patterns)
  foreach(dir IN LISTS ARGN)
    foreach(ext h hpp hh cpp cc cxx)
      list(APPEND patterns "${SOURCE_DIR}/${dir}/*.${ext}")
    endforeach()
  endforeach()
  file(GLOB_RECURSE found ${patterns})
  if(NOT found)
    message(FATAL_ERROR "no sources found under ${ARGN} in ${SOURCE_DIR}: nothing was checked")
  endif()
  set(${out} ${found} PARENT_SCOPE)
endfunction()

# Fails naming the file and the line when a source has a line matching `regex`.
function(refuse sources regex what)
  foreach(source IN LISTS sources)
    file(STRINGS "${source}" hits REGEX "${regex}")
    if(hits)
      message(FATAL_ERROR "${source} ${what}: ${hits}")
    endif()
  endforeach()
endfunction()

sources_under(earners calib firmware/sense firmware/patient firmware/render)
set(calibration_runners
  firmware/cli/calibrate_command.cpp
  firmware/cli/calibrate_live.cpp
  firmware/cli/calibrate_scan.cpp
  firmware/cli/calibrate_stages.h
  firmware/app/calibration_run.cpp
  firmware/app/include/touchshell/app/calibration_run.h)
foreach(file IN LISTS calibration_runners)
  if(NOT EXISTS "${SOURCE_DIR}/${file}")
    message(FATAL_ERROR "${file} is gone: the truth isolation check names it (update the list)")
  endif()
  list(APPEND earners "${SOURCE_DIR}/${file}")
endforeach()
refuse("${earners}" "#[ \t]*include[ \t]*[<\"][^\">]*(sim|eval)/" "includes a simulator or evaluation header")

sources_under(app firmware/app firmware/web firmware/store)
refuse("${app}" "#[ \t]*include[ \t]*[<\"][^\">]*(eval/|sim/truth\\.h)" "includes the truth or an evaluation header")
refuse("${app}" "truth[ \t]*\\(" "asks for the simulator's truth")

list(LENGTH earners earner_count)
list(LENGTH app app_count)
message(STATUS "truth isolation holds (${earner_count} calib, sense, patient, render and calibration-runner sources, "
               "${app_count} app sources checked)")
