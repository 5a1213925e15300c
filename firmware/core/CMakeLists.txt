# firmware/core: geometry, camera model, meshes, ray casting, the lookup table, board files,
# logging, errors.
foreach(_backend IN LISTS TOUCHSHELL_HW_BACKENDS)
  if(TOUCHSHELL_WITH_${_backend})
    set(TS_BUILT_${_backend} true)
  else()
    set(TS_BUILT_${_backend} false)
  endif()
endforeach()
configure_file(src/build_info.cpp.in "${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp" @ONLY)

touchshell_library(touchshell_core LAYER core
  SOURCES
    src/atomic_file.cpp
    src/board.cpp src/board_sim.cpp src/calibration_target.cpp
    src/camera_model.cpp
    src/log.cpp
    src/lookup_table.cpp
    src/mesh.cpp
    src/mesh_io.cpp
    src/ply_format.cpp
    src/process_usage.cpp
    src/ray_caster.cpp
    src/rigid_transform.cpp
    "${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp"
  PUBLIC_DEPS Eigen3::Eigen spdlog::spdlog fmt::fmt nlohmann_json::nlohmann_json
  PRIVATE_DEPS embree tinyobjloader::tinyobjloader Threads::Threads ZLIB::ZLIB)
