find_package(benchmark REQUIRED)
add_executable(core_bench core/ray_caster_bench.cpp)
target_link_libraries(core_bench PRIVATE touchshell_core benchmark::benchmark touchshell_warnings)
target_compile_definitions(core_bench PRIVATE TOUCHSHELL_SHARED_DIR="${TOUCHSHELL_SHARED_DIR}")

add_executable(sim_bench sim/rig_bench.cpp)
target_link_libraries(sim_bench PRIVATE touchshell_sim opencv_imgproc benchmark::benchmark touchshell_warnings)
target_compile_definitions(sim_bench PRIVATE TOUCHSHELL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(calib_bench calib/scan_bench.cpp calib/lut_bench.cpp)
target_link_libraries(calib_bench PRIVATE touchshell_calib touchshell_sim benchmark::benchmark touchshell_warnings)
target_compile_definitions(calib_bench PRIVATE TOUCHSHELL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

