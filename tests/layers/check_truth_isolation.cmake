# The simulator's ground truth must be unreachable from calibration and sensing:
#  1. the layer table does not let calib or sense link sim or eval (the only code that reads
#     the truth), so touchshell_library() refuses such a link at configure time;
#  2. no source under calib/ or firmware/sense/ includes a simulator header (their include
#     paths do not contain it either, so such an include could not compile).
cmake_policy(SET CMP0057 NEW)  # IN_LIST in script mode
include("${SOURCE_DIR}/cmake/TouchshellLayers.cmake")
foreach(layer calib sense)
  foreach(forbidden sim eval)
    if(forbidden IN_LIST TOUCHSHELL_LAYER_USES_${layer})
      message(FATAL_ERROR "layer ${layer} may use ${forbidden}: the truth would be reachable")
    endif()
  endforeach()
endforeach()
file(GLOB_RECURSE sources "${SOURCE_DIR}/calib/*.h" "${SOURCE_DIR}/calib/*.cpp"
     "${SOURCE_DIR}/firmware/sense/*.h" "${SOURCE_DIR}/firmware/sense/*.cpp")
foreach(source IN LISTS sources)
  file(STRINGS "${source}" hits REGEX "#include[ \t]*[<\"][^\">]*sim/")
  if(hits)
    message(FATAL_ERROR "${source} includes a simulator header: ${hits}")
  endif()
endforeach()
list(LENGTH sources count)
message(STATUS "truth isolation holds (${count} calib/sense sources checked)")
