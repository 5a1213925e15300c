// Writes a small, valid lookup table for the fuzzer to start from: a bowl seen by two small
// cameras and a small projector (a table of the real rig is 37 MB, too slow to mutate).
//   lut_seed OUT.bin
#include <cstdio>

#include "bowl_mesh.h"
#include "touchshell/calib/lut_builder.h"

int main(int argc, char** argv) {
  using namespace touchshell;
  if (argc != 2) {
    std::fprintf(stderr, "usage: lut_seed OUT.bin\n");
    return 2;
  }
  TriangleMesh bowl = testing::bowl_mesh(20, 100, 340, 40, 50);
  calib::LutInput input;
  input.cameras.push_back({"a", CameraModel({40, 30}, {40, 40, 19.5, 14.5}), Rigid3d()});
  input.cameras.push_back({"b", CameraModel({40, 30}, {60, 60, 19.5, 14.5}),
                           camera_from_world_look_at({60, 0, 0}, {40, 0, 300}, {0, -1, 0})});
  input.projector = {"p", CameraModel({64, 36}, {80, 80, 31.5, 17.5}), camera_from_world_look_at({0, -20, -20}, {0, 0, 320}, {0, -1, 0})};
  input.surface = &bowl;
  input.board_id = "seed";
  input.calibration_id = "seed";
  auto lut = calib::build_lookup_table(input, {});
  if (!lut) {
    std::fprintf(stderr, "%s\n", lut.error().message.c_str());
    return 1;
  }
  if (auto s = lut->write(argv[1]); !s) {
    std::fprintf(stderr, "%s\n", s.error().message.c_str());
    return 1;
  }
  std::printf("%s: %zu bytes\n", argv[1], lut->bytes().size());
  return 0;
}
