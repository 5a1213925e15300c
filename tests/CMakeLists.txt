# Tests mirror the code: tests/core/x_test.cpp tests firmware/core/src/x.cpp.
find_package(GTest REQUIRED)
include(GoogleTest)

add_library(touchshell_test_support STATIC support/test_support.cpp support/golden_image.cpp)
target_include_directories(touchshell_test_support PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/support")
target_link_libraries(touchshell_test_support PUBLIC GTest::gtest touchshell_warnings opencv_core PRIVATE opencv_imgproc opencv_imgcodecs)
target_compile_definitions(touchshell_test_support PRIVATE
  TOUCHSHELL_SHARED_DIR="${TOUCHSHELL_SHARED_DIR}"
  TOUCHSHELL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The default head on the sim board's true shell, drawn: shared by render_tests and
# patient_tests (their golden images).
add_library(touchshell_true_head_scene STATIC support/true_head_scene.cpp)
target_link_libraries(touchshell_true_head_scene PUBLIC touchshell_test_support touchshell_render touchshell_sim opencv_imgproc touchshell_warnings)

# touchshell_test(<name> [SERIAL] SOURCES ... LIBS ...): one gtest program, each test case
# its own ctest test. SERIAL: its tests run with no other test beside them (RUN_SERIAL).
function(touchshell_test name)
  cmake_parse_arguments(ARG "SERIAL" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} touchshell_test_support GTest::gtest_main
                        GTest::gmock touchshell_warnings)
  set(_properties TIMEOUT 600)
  if(ARG_SERIAL)
    list(APPEND _properties RUN_SERIAL TRUE)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${_properties})
endfunction()

touchshell_test(core_tests
  SOURCES
    core/atomic_file_test.cpp
    core/board_test.cpp
    core/calibration_target_test.cpp
    core/camera_model_test.cpp
    core/log_test.cpp
    core/lookup_table_test.cpp
    core/mesh_test.cpp
    core/mesh_io_test.cpp
    core/process_usage_test.cpp
    core/ray_caster_test.cpp
    core/rigid_transform_test.cpp
  LIBS touchshell_core ${OpenCV_LIBS})
target_compile_definitions(core_tests PRIVATE TOUCHSHELL_TEST_ALLOCATOR="glibc")

# The process's count of its memory again, under jemalloc, as the daemon links it.
if(TOUCHSHELL_DAEMON_ALLOCATOR STREQUAL "jemalloc")
  touchshell_test(jemalloc_tests SOURCES core/process_usage_test.cpp LIBS touchshell_core PkgConfig::JEMALLOC)
  target_compile_definitions(jemalloc_tests PRIVATE TOUCHSHELL_TEST_ALLOCATOR="jemalloc")
endif()

touchshell_test(sim_tests
  SOURCES sim/jig_script_test.cpp sim/rig_test.cpp sim/scenario_test.cpp sim/shells_test.cpp sim/camera_clock_test.cpp
  LIBS touchshell_sim touchshell_core opencv_calib3d opencv_imgproc)

# OpenCV's structured_light (contrib): only as the comparison for the import of its captures.
find_package(OpenCV 4.6 REQUIRED COMPONENTS structured_light)
touchshell_test(calib_tests
  SOURCES calib/camera_calibration_test.cpp calib/projector_calibration_test.cpp calib/lut_builder_test.cpp calib/capture_files_test.cpp calib/scan_capture_test.cpp calib/guided_capture_test.cpp
  LIBS touchshell_calib touchshell_sim opencv_structured_light opencv_aruco)

touchshell_test(sense_tests
  SOURCES sense/segmentation_test.cpp sense/camera_to_projector_test.cpp sense/fusion_test.cpp sense/tracking_test.cpp sense/pipeline_test.cpp sense/frame_pairing_test.cpp
          eval/frame_set_timing_test.cpp
  LIBS touchshell_sense touchshell_eval opencv_imgproc)

# The daemon's own tests run alone: they boot touchshelld, which calibrates and senses in
# real time while the sim renders four cameras inside its capture threads. Beside another
# test on a 2-core machine it missed a scenario's touch (CI, 2026-12-21; the #26 note).
touchshell_test(app_tests SERIAL
  SOURCES app/device_probe_test.cpp app/touchshelld_test.cpp app/systemd_test.cpp app/lifecycle_test.cpp app/button_test.cpp app/accuracy_test_test.cpp
          app/board_device_set_test.cpp app/test_hooks_test.cpp app/calibration_run_test.cpp
  LIBS touchshell_app touchshell_store)
target_compile_definitions(app_tests PRIVATE TOUCHSHELLD_PATH="$<TARGET_FILE:touchshelld>" TOUCHSHELL_TOOL_PATH="$<TARGET_FILE:touchshell>")
add_dependencies(app_tests touchshell)

touchshell_test(web_tests
  SOURCES web/auth_test.cpp web/request_test.cpp web/static_files_test.cpp web/settings_test.cpp web/event_stream_test.cpp
          web/debrief_export_test.cpp web/http_front_test.cpp web/http_test.cpp
  LIBS touchshell_web PkgConfig::CPP_HTTPLIB)

# The parsers' fuzz corpora replayed (tests/fuzz/parser_targets.h): CI runs every saved input.
touchshell_test(fuzz_corpus_tests
  SOURCES fuzz/corpus_replay_test.cpp fuzz/parser_targets.cpp
  LIBS touchshell_core touchshell_patient touchshell_hw touchshell_web touchshell_sim touchshell_render)
target_include_directories(fuzz_corpus_tests PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/fuzz")

# The API over real HTTP against touchshelld on the sim board (docs/api.md, every route);
# alone, as the daemon's own tests are (its training senses in real time).
touchshell_test(api_tests SERIAL
  SOURCES web/api_test.cpp web/https_test.cpp
  LIBS touchshell_store nlohmann_json::nlohmann_json PkgConfig::CPP_HTTPLIB)
target_compile_definitions(api_tests PRIVATE TOUCHSHELLD_PATH="$<TARGET_FILE:touchshelld>" TOUCHSHELLD_ALLOCATOR="${TOUCHSHELL_DAEMON_ALLOCATOR}")
add_dependencies(api_tests touchshelld touchshell)
add_dependencies(app_tests touchshelld touchshell)  # the daemon calibrates through the tool

touchshell_test(cli_tests
  SOURCES cli/touchshell_test.cpp cli/calibrate_test.cpp cli/calibrate_live_test.cpp cli/lut_command_test.cpp cli/scan_test.cpp cli/sim_snapshot_test.cpp
  LIBS touchshell_core touchshell_calib touchshell_sim touchshell_eval opencv_imgcodecs)
target_compile_definitions(cli_tests PRIVATE TOUCHSHELL_TOOL_PATH="$<TARGET_FILE:touchshell>")
add_dependencies(cli_tests touchshell)
# `touchshell sense` senses the sim cameras in real time: alone, like the daemon's tests.
# Beside a calibration test on a 2-core machine it saw a drag in 5 frames instead of more
# than 10, and missed a recording's touch (CI, 2026-12-21).
touchshell_test(sense_command_tests SERIAL
  SOURCES cli/sense_command_test.cpp
  LIBS touchshell_core touchshell_calib touchshell_sim touchshell_eval opencv_imgcodecs)
target_compile_definitions(sense_command_tests PRIVATE TOUCHSHELL_TOOL_PATH="$<TARGET_FILE:touchshell>")
add_dependencies(sense_command_tests touchshell)

# The layer rules of cmake/TouchshellLayers.cmake are enforced at configure time; this test
# configures a small project that breaks one and checks that CMake refuses it.
add_test(NAME layers.forbidden_link_is_rejected
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/layer_check
          -P ${CMAKE_CURRENT_SOURCE_DIR}/layers/check_forbidden_link.cmake)

add_test(NAME layers.truth_is_unreachable_from_what_earns_answers
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/layers/check_truth_isolation.cmake)
add_test(NAME layers.truth_isolation_refuses_each_breach
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/truth_isolation_check
          -P ${CMAKE_CURRENT_SOURCE_DIR}/layers/check_truth_isolation_refuses.cmake)

touchshell_test(render_tests
  SOURCES render/projector_renderer_test.cpp render/render_loop_test.cpp render/display_mode_test.cpp render/kms_output_test.cpp
          render/head_content_test.cpp render/head_render_test.cpp render/face_landmarks_test.cpp render/content_fit_test.cpp
  LIBS touchshell_render touchshell_sim touchshell_eval touchshell_true_head_scene opencv_imgproc opencv_imgcodecs PkgConfig::LIBDRM)

touchshell_test(patient_tests
  SOURCES patient/regions_test.cpp patient/findings_test.cpp patient/exam_test.cpp patient/case_test.cpp patient/debrief_test.cpp patient/speech_test.cpp patient/patient_test.cpp
          patient/patient_exam_test.cpp patient/patient_chain_test.cpp
          patient/patient_render_test.cpp
  LIBS touchshell_patient touchshell_render touchshell_sense touchshell_sim touchshell_eval touchshell_devices touchshell_true_head_scene opencv_imgproc opencv_imgcodecs)

touchshell_test(store_tests
  SOURCES store/store_test.cpp store/store_power_loss_test.cpp store/crash_vfs.cpp
  LIBS touchshell_store PkgConfig::SQLITE3)
target_compile_definitions(store_tests PRIVATE TOUCHSHELL_TOOL_PATH="$<TARGET_FILE:touchshell>")
add_dependencies(store_tests touchshell)

# The panel in a real browser: Playwright (npm playwright-core, installed by run.sh from
# tests/browser/package-lock.json) drives Debian's chromium headless against touchshelld on
# the sim board.
add_test(NAME Browser.Panel COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/browser/run.sh")
# RESOURCE_LOCK: the two share tests/browser's node_modules, which run.sh may install.
set_tests_properties(Browser.Panel PROPERTIES TIMEOUT 600 RESOURCE_LOCK browser
  ENVIRONMENT "TOUCHSHELLD=$<TARGET_FILE:touchshelld>;TOUCHSHELL_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
# The panel over HTTPS as on a networked box: the certificate pinned, a restart survived.
add_test(NAME Browser.Https COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/browser/run.sh" https.test.mjs)
set_tests_properties(Browser.Https PROPERTIES TIMEOUT 300 RESOURCE_LOCK browser
  ENVIRONMENT "TOUCHSHELLD=$<TARGET_FILE:touchshelld>;TOUCHSHELL_SOURCE_DIR=${PROJECT_SOURCE_DIR}")

# The Debian package (CPack): its layout, the installed board, and the installed unit
# through systemd-analyze verify.
add_test(NAME Package.DebianPackage COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/package/check_package.sh" "${PROJECT_BINARY_DIR}")
set_tests_properties(Package.DebianPackage PROPERTIES TIMEOUT 600)

touchshell_test(hw_tests
  SOURCES hw/backoff_test.cpp hw/retry_test.cpp hw/v4l2_format_test.cpp hw/v4l2_camera_test.cpp hw/user_space_v4l2_test.cpp hw/replay_camera_test.cpp
          hw/libcamera_stream_test.cpp hw/libcamera_camera_test.cpp hw/camera_inventory_test.cpp hw/pwm_trigger_test.cpp
          devices/camera_trigger_test.cpp
  LIBS touchshell_hw opencv_imgcodecs opencv_imgproc)
