# firmware/app: the daemon, touchshelld.
add_library(touchshell_app STATIC daemon.cpp device_probe.cpp)
set_target_properties(touchshell_app PROPERTIES TOUCHSHELL_LAYER app)
target_include_directories(touchshell_app PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(touchshell_app PRIVATE touchshell_warnings)
touchshell_link(touchshell_app PUBLIC touchshell_core PRIVATE touchshell_sim Threads::Threads)

add_executable(touchshelld touchshelld.cpp)
target_link_libraries(touchshelld PRIVATE touchshell_app CLI11::CLI11 touchshell_warnings)
