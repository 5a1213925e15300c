# firmware/app: the daemon, touchshelld.
touchshell_library(touchshell_app LAYER app
  SOURCES daemon.cpp daemon_web.cpp daemon_states.cpp daemon_calibration.cpp daemon_accuracy.cpp daemon_case.cpp calibration_run.cpp board_device_set.cpp device_probe.cpp kms_projector.cpp notify.cpp training.cpp button.cpp accuracy_test.cpp case_library.cpp
  PUBLIC_DEPS touchshell_core touchshell_store touchshell_calib touchshell_sim touchshell_hw touchshell_patient
  PRIVATE_DEPS touchshell_sense touchshell_render touchshell_web Threads::Threads PkgConfig::LIBSYSTEMD opencv_imgproc)

target_compile_definitions(touchshell_app PRIVATE TOUCHSHELL_SOURCE_CASES_DIR="${PROJECT_SOURCE_DIR}/cases")

add_executable(touchshelld touchshelld.cpp)
target_link_libraries(touchshelld PRIVATE touchshell_app CLI11::CLI11 touchshell_warnings)
# The daemon allocates and frees camera and projector images at every frame, from many
# threads; glibc's heap fragmented under that (190 MB held free in training), jemalloc's does
# not. A sanitizer brings its own malloc, so such a build keeps glibc's (TouchshellOptions.cmake).
if(TOUCHSHELL_DAEMON_ALLOCATOR STREQUAL "jemalloc")
  target_link_libraries(touchshelld PRIVATE PkgConfig::JEMALLOC)
endif()
