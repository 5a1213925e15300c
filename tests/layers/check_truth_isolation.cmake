# The simulator's ground truth must be unreachable from calibration and sensing:
#  1. the layer table does not let calib or sense link sim or eval (the only code that reads
#     the truth), so touchshell_library() refuses such a link at configure time;
#  2. no source under calib/ or firmware/sense/ includes a simulator header (their include
#     paths do not contain it either, so such an include could not compile);
#  3. nor does the code that runs a calibration for the CLI and the daemon: the calibrate
#     commands and the daemon's calibration run. They reach devices through DeviceSet and
#     the board file, the same on every board; the sim rig is made only where devices are
#     opened (firmware/cli/board_devices.cpp, the daemon's BoardDevices).
cmake_policy(SET CMP0057 NEW)  # IN_LIST in script mode
include("${SOURCE_DIR}/cmake/TouchshellLayers.cmake")
foreach(layer calib sense)
  foreach(forbidden sim eval)
    if(forbidden IN_LIST TOUCHSHELL_LAYER_USES_${layer})
      message(FATAL_ERROR "layer ${layer} may use ${forbidden}: the truth would be reachable")
    endif()
  endforeach()
endforeach()
set(patterns)
foreach(dir calib firmware/sense)
  foreach(ext h hpp hh cpp cc cxx)
    list(APPEND patterns "${SOURCE_DIR}/${dir}/*.${ext}")
  endforeach()
endforeach()
file(GLOB_RECURSE sources ${patterns})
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
  list(APPEND sources "${SOURCE_DIR}/${file}")
endforeach()
list(LENGTH sources count)
# calib/ has sources since camera calibration landed; finding none means the glob is broken.
if(count EQUAL 0)
  message(FATAL_ERROR "no calib/ or firmware/sense/ sources found under ${SOURCE_DIR}: nothing was checked")
endif()
foreach(source IN LISTS sources)
  file(STRINGS "${source}" hits REGEX "#[ \t]*include[ \t]*[<\"][^\">]*sim/")
  if(hits)
    message(FATAL_ERROR "${source} includes a simulator header: ${hits}")
  endif()
endforeach()
list(LENGTH sources count)
message(STATUS "truth isolation holds (${count} calib, sense and calibration-runner sources checked)")
