# The layers of DESIGN.md §3, made visible and checked in the build.
#
# Every touchshell library declares its layer. A library may link only libraries of the
# layers its own layer is allowed to use; anything else is a configure-time error. This is
# what keeps the simulator's ground truth out of the code that earns its answers: `calib`,
# `sense`, `patient` and `render` may not link `sim` or `eval` (the only code that reads the
# truth), and `app`, which holds a sim board's rig as its devices, may not link `eval`
# (tests/layers/check_truth_isolation.cmake checks the sources too).
# Headers follow the same rule: each library publishes only its own include/ folder.
#
# layer      may use
set(TOUCHSHELL_LAYER_USES_core      "")
set(TOUCHSHELL_LAYER_USES_devices   "core")                 # device interfaces
set(TOUCHSHELL_LAYER_USES_hw        "core;devices")         # real backends
set(TOUCHSHELL_LAYER_USES_sim       "core;devices")         # simulated backends + truth
set(TOUCHSHELL_LAYER_USES_calib     "core;devices")         # interfaces only, no backends
set(TOUCHSHELL_LAYER_USES_sense     "core")
set(TOUCHSHELL_LAYER_USES_render    "core")
set(TOUCHSHELL_LAYER_USES_patient   "core;devices;render")
set(TOUCHSHELL_LAYER_USES_eval      "core;devices;sim;calib;sense;render")
set(TOUCHSHELL_LAYER_USES_app       "core;devices;hw;sim;calib;sense;render;patient;app")  # the daemon, the store and the web are one layer; no eval: it reads the truth
set(TOUCHSHELL_LAYERS core devices hw sim calib sense render patient eval app)

# touchshell_library(<target> LAYER <layer> SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
# Creates a static library whose public headers are <dir>/include.
function(touchshell_library target)
  cmake_parse_arguments(ARG "" "LAYER" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  if(NOT ARG_LAYER IN_LIST TOUCHSHELL_LAYERS)
    message(FATAL_ERROR "${target}: unknown layer '${ARG_LAYER}' (known: ${TOUCHSHELL_LAYERS})")
  endif()
  add_library(${target} STATIC ${ARG_SOURCES})
  set_target_properties(${target} PROPERTIES TOUCHSHELL_LAYER ${ARG_LAYER})
  set_property(GLOBAL APPEND PROPERTY TOUCHSHELL_LAYER_TARGETS ${target})
  target_include_directories(${target} PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
  target_link_libraries(${target} PRIVATE touchshell_warnings)
  touchshell_link(${target} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
endfunction()

# touchshell_link(<target> [PUBLIC ...] [PRIVATE ...]): target_link_libraries with the
# layer check. Targets without a layer (executables, tests) may link anything.
function(touchshell_link target)
  cmake_parse_arguments(ARG "" "" "PUBLIC;PRIVATE" ${ARGN})
  get_target_property(_layer ${target} TOUCHSHELL_LAYER)
  foreach(_dep IN LISTS ARG_PUBLIC ARG_PRIVATE)
    if(_layer AND TARGET ${_dep})
      get_target_property(_dep_layer ${_dep} TOUCHSHELL_LAYER)
      if(_dep_layer AND NOT _dep_layer IN_LIST TOUCHSHELL_LAYER_USES_${_layer})
        message(FATAL_ERROR "layer rule: ${target} (layer ${_layer}) may not link ${_dep} "
                            "(layer ${_dep_layer}); ${_layer} may use: "
                            "${TOUCHSHELL_LAYER_USES_${_layer}} (DESIGN.md §3)")
      endif()
    endif()
  endforeach()
  target_link_libraries(${target} PUBLIC ${ARG_PUBLIC} PRIVATE ${ARG_PRIVATE})
endfunction()

# touchshell_check_layers(): run once at the end of the top-level CMakeLists. Checks every
# link of every layer library, including links made with plain target_link_libraries and
# links to targets defined later, which touchshell_link cannot see when it runs.
function(touchshell_check_layers)
  get_property(_targets GLOBAL PROPERTY TOUCHSHELL_LAYER_TARGETS)
  foreach(_target IN LISTS _targets)
    get_target_property(_layer ${_target} TOUCHSHELL_LAYER)
    get_target_property(_links ${_target} LINK_LIBRARIES)
    get_target_property(_interface ${_target} INTERFACE_LINK_LIBRARIES)
    foreach(_dep IN LISTS _links _interface)
      string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" _dep "${_dep}")
      if(TARGET ${_dep})
        get_target_property(_dep_layer ${_dep} TOUCHSHELL_LAYER)
        if(_dep_layer AND NOT _dep_layer STREQUAL _layer AND NOT _dep_layer IN_LIST TOUCHSHELL_LAYER_USES_${_layer})
          message(FATAL_ERROR "layer rule: ${_target} (layer ${_layer}) may not link ${_dep} "
                              "(layer ${_dep_layer}); ${_layer} may use: "
                              "${TOUCHSHELL_LAYER_USES_${_layer}} (DESIGN.md §3)")
        endif()
      endif()
    endforeach()
  endforeach()
endfunction()
