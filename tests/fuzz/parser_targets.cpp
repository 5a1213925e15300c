#include "parser_targets.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "touchshell/core/board.h"
#include "touchshell/core/mesh_io.h"
#include "touchshell/hw/replay_camera.h"
#include "touchshell/patient/case.h"
#include "touchshell/patient/findings.h"
#include "touchshell/render/gltf_content.h"
#include "touchshell/sim/scenario.h"
#include "touchshell/web/request.h"
#include "touchshell/web/settings.h"

namespace touchshell::fuzz {
namespace {

std::string text_of(const uint8_t* data, size_t size) { return std::string(reinterpret_cast<const char*>(data), size); }

// The reader takes a path: the bytes go to a file of this process's own (the fuzzer runs
// one input at a time).
std::filesystem::path scratch_file(const std::string& extension, const uint8_t* data, size_t size) {
  const auto path = std::filesystem::temp_directory_path() / ("touchshell-fuzz-" + std::to_string(::getpid()) + extension);
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

// A JSON body as the web reads it (parse errors are answers, not exceptions).
nlohmann::json json_of(const uint8_t* data, size_t size) { return nlohmann::json::parse(data, data + size, nullptr, false); }

}  // namespace

bool board_file(const uint8_t* data, size_t size) {
  const nlohmann::json document = json_of(data, size);
  if (document.is_discarded()) return false;
  return static_cast<bool>(parse_board(document, "/fuzz/board.json"));
}

bool mesh_file(const uint8_t* data, size_t size) {
  if (size == 0) return false;
  const auto path = scratch_file((data[0] & 1) != 0 ? ".ply" : ".obj", data + 1, size - 1);
  const bool read = static_cast<bool>(read_mesh(path));
  std::filesystem::remove(path);
  return read;
}

bool case_file(const uint8_t* data, size_t size) { return static_cast<bool>(patient::case_from_json(text_of(data, size), "fuzz", "/fuzz/case.json")); }

bool findings_body(const uint8_t* data, size_t size) {
  const nlohmann::json body = json_of(data, size);
  if (body.is_discarded()) return false;
  std::string key;
  const auto findings = patient::findings_from_json(body, {}, &key);
  if (findings) (void)patient::to_json(*findings);
  return static_cast<bool>(findings);
}

bool settings_body(const uint8_t* data, size_t size) {
  const nlohmann::json body = json_of(data, size);
  if (body.is_discarded() || !body.is_object()) return false;
  try {
    (void)web::apply_settings(nlohmann::json::object(), body);
    return true;
  } catch (const web::ApiError&) {
    return false;  // the 422 the route answers
  }
}

bool frame_index(const uint8_t* data, size_t size) { return static_cast<bool>(hw::parse_frame_index(text_of(data, size), "/fuzz/recording/cam0")); }

bool scenario_file(const uint8_t* data, size_t size) {
  const nlohmann::json document = json_of(data, size);
  if (document.is_discarded()) return false;
  return static_cast<bool>(sim::parse_scenario(document, "/fuzz/scenario.json"));
}

bool gltf_file(const uint8_t* data, size_t size) {
  const auto path = scratch_file(".glb", data, size);
  const bool read = static_cast<bool>(render::read_head_glb(path));
  std::filesystem::remove(path);
  return read;
}

std::span<const Target> targets() {
  static const Target all[] = {{"board", board_file},       {"mesh", mesh_file},         {"case", case_file},
                               {"findings", findings_body}, {"settings", settings_body}, {"frame_index", frame_index},
                               {"scenario", scenario_file}, {"gltf", gltf_file}};
  return all;
}

}  // namespace touchshell::fuzz
