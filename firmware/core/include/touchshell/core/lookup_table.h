#pragma once
// The lookup table (LUT) that run time stands on: for every camera pixel and every
// projector pixel, the surface point (GFX3) they share, its normal, and the pixels of the
// other spaces, found in constant time from any of the three (docs/lut.md).
//
// The table lives in one byte buffer whose layout is the file's (lut.bin): assembled from
// samples (calibration's builder, calib/lut_builder.h, makes them), written whole, and
// loaded back with mmap after every size, offset and checksum is checked. A table is
// immutable once made; queries are thread-safe.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "touchshell/core/camera_model.h"
#include "touchshell/core/result.h"

namespace touchshell {

inline constexpr int kMaxLutCameras = 8;
inline constexpr uint32_t kLutVersion = 1;

// One camera pixel's entry.
struct CameraSample {
  Eigen::Vector3f gfx3 = Eigen::Vector3f::Zero();
  Eigen::Vector3f normal = Eigen::Vector3f::Zero();  // unit, the surface's
  float confidence = 0;  // |normal . ray|: 1 head-on, toward 0 at grazing angles
  Eigen::Vector2f pro2 = Eigen::Vector2f::Zero();
  uint8_t region = 0;  // filled by the scenario (0: none yet)
};

// What sensing needs of a camera pixel, decoded without the rest (LookupTable::camera_pro2).
struct CameraPro2 {
  Eigen::Vector2f pro2 = Eigen::Vector2f::Zero();
  float confidence = 0;
};

// One projector pixel's entry.
struct ProjectorSample {
  Eigen::Vector3f gfx3 = Eigen::Vector3f::Zero();
  Eigen::Vector3f normal = Eigen::Vector3f::Zero();
  std::array<std::optional<Eigen::Vector2f>, kMaxLutCameras> cam2;  // per camera, if it sees the point
  uint8_t region = 0;
};

struct NearestSample {
  Eigen::Vector2i pro2;  // the projector pixel whose surface point is nearest
  float distance_mm = 0;
  ProjectorSample sample;
};

// What a table is made of: per space, the pixels with an entry, in increasing pixel index
// (y * width + x).
struct LutContents {
  std::vector<ImageSize> cameras;  // 1 to kMaxLutCameras
  ImageSize projector;
  std::string board_id;        // the board's name: a table only loads for its own board
  std::string calibration_id;  // names the calibration it came from
  std::vector<std::vector<std::pair<uint32_t, CameraSample>>> camera_samples;  // per camera
  std::vector<std::pair<uint32_t, ProjectorSample>> projector_samples;
};

struct LutExpectation {
  std::string board_id;  // empty: any board
  int cameras = -1;      // -1: any count
};

// The bytes with the header's checksum rewritten to match them (unchanged when too short to
// hold a header). For the fuzzer and the tests, which damage a table and want the damage to
// reach the layout checks behind the checksum.
std::vector<uint8_t> with_matching_checksum(std::span<const uint8_t> bytes);

class LookupTable {
 public:
  // Encodes the samples into the file's layout. Errors: sizes or IDs out of range, pixels
  // out of order or outside the image.
  static Result<LookupTable> assemble(const LutContents& contents);
  // Maps the file and checks it: magic, version, sizes, offsets, checksum, the board. Any
  // problem is an error that names the file and what is wrong.
  static Result<LookupTable> load(const std::filesystem::path& file, const LutExpectation& expect = {});
  // The same checks on bytes in memory (copied); `name` is used in the errors.
  static Result<LookupTable> parse(std::span<const uint8_t> bytes, const std::string& name,
                                   const LutExpectation& expect = {});

  LookupTable(LookupTable&&) noexcept;
  LookupTable& operator=(LookupTable&&) noexcept;
  ~LookupTable();

  Status write(const std::filesystem::path& file) const;  // atomically
  std::span<const uint8_t> bytes() const;

  int camera_count() const;
  ImageSize camera_size(int camera) const;
  ImageSize projector_size() const;
  std::string board_id() const;
  std::string calibration_id() const;
  size_t camera_entries(int camera) const;  // pixels with an entry
  size_t projector_entries() const;
  // PRO2's fixed point in the file: (pixel + 0.5) * 2^bits as 16 bits (docs/lut.md).
  uint32_t pro2_subpixel_bits() const;

  // Whole pixels; empty where the table has no entry (or outside the image).
  std::optional<CameraSample> camera(int camera, int x, int y) const;
  std::optional<ProjectorSample> projector(int x, int y) const;
  // The camera pixel's PRO2 and confidence only: sensing's per-pixel lookup, which skips
  // decoding the point and the normal.
  std::optional<CameraPro2> camera_pro2(int camera, int x, int y) const;
  // Sub-pixel: bilinear between the four neighbours when all four have entries, else the
  // nearest pixel's entry.
  std::optional<CameraSample> camera_at(int camera, const Eigen::Vector2d& pixel) const;
  std::optional<ProjectorSample> projector_at(const Eigen::Vector2d& pixel) const;
  // GFX3 -> the nearest projector pixel's surface point, through a grid index built on
  // first use; empty when none lies within max_distance_mm.
  std::optional<NearestSample> nearest(const Eigen::Vector3f& gfx3, float max_distance_mm) const;

  struct Impl;  // opaque: the buffer and the views into it

 private:
  explicit LookupTable(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace touchshell
