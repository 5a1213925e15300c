#include "touchshell/core/lookup_table.h"

#include <gtest/gtest.h>

#include <random>

#include "test_support.h"

namespace touchshell {
namespace {

// A small table assembled from known samples: two cameras of 16 x 12, a projector of 32 x 18.
// The projector pixel (x, y) has its point at (x, y, 300 + x) mm; camera 0 sees the left
// half (CAM2 = (x / 2, y / 2)), camera 1 the top rows; camera pixels hold PRO2 = (2x, 1.5y).
LutContents small_contents() {
  LutContents c;
  c.cameras = {{16, 12}, {16, 12}};
  c.projector = {32, 18};
  c.board_id = "test-board";
  c.calibration_id = "test-1";
  c.camera_samples.resize(2);
  for (int cam = 0; cam < 2; ++cam) {
    for (int y = 2; y < 10; ++y) {
      for (int x = 3; x < 13; ++x) {
        CameraSample s;
        s.gfx3 = {static_cast<float>(x), static_cast<float>(y), 300.0f + x};
        s.normal = Eigen::Vector3f(0, 0, -1);
        s.confidence = 0.25f + 0.05f * static_cast<float>(x);
        s.pro2 = {2.0f * static_cast<float>(x), 1.5f * static_cast<float>(y)};
        s.region = static_cast<uint8_t>(cam + 1);
        c.camera_samples[static_cast<size_t>(cam)].emplace_back(static_cast<uint32_t>(y * 16 + x), s);
      }
    }
  }
  for (int y = 1; y < 17; ++y) {
    for (int x = 1; x < 31; ++x) {
      ProjectorSample s;
      s.gfx3 = {static_cast<float>(x), static_cast<float>(y), 300.0f + x};
      s.normal = Eigen::Vector3f(0, 0.6f, -0.8f);
      if (x < 16) s.cam2[0] = Eigen::Vector2f(x / 2.0f, y / 2.0f);
      if (y < 6) s.cam2[1] = Eigen::Vector2f(x / 4.0f, y / 1.0f);
      c.projector_samples.emplace_back(static_cast<uint32_t>(y * 32 + x), s);
    }
  }
  return c;
}

LookupTable small_table() {
  auto lut = LookupTable::assemble(small_contents());
  if (!lut) throw std::runtime_error(lut.error().message);
  return std::move(*lut);
}

TEST(LookupTable, GivesBackWhatItWasMadeOfToItsPrecision) {
  const LookupTable lut = small_table();
  EXPECT_EQ(lut.camera_count(), 2);
  EXPECT_EQ(lut.camera_size(1), (ImageSize{16, 12}));
  EXPECT_EQ(lut.projector_size(), (ImageSize{32, 18}));
  EXPECT_EQ(lut.board_id(), "test-board");
  EXPECT_EQ(lut.calibration_id(), "test-1");
  EXPECT_EQ(lut.camera_entries(0), 80u);
  EXPECT_EQ(lut.projector_entries(), 480u);
  const auto c = lut.camera(1, 7, 5);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->gfx3, Eigen::Vector3f(7, 5, 307));
  EXPECT_NEAR((c->normal - Eigen::Vector3f(0, 0, -1)).norm(), 0, 1e-4);
  EXPECT_NEAR(c->confidence, 0.6f, 1e-4f);
  EXPECT_NEAR((c->pro2 - Eigen::Vector2f(14, 7.5f)).norm(), 0, 1.0f / 32);  // 1/32 px steps for 32 px
  EXPECT_EQ(c->region, 2);
  EXPECT_FALSE(lut.camera(1, 2, 5));   // no entry there
  EXPECT_FALSE(lut.camera(1, 16, 5));  // outside the image
  EXPECT_FALSE(lut.camera(2, 7, 5));   // no third camera
  // Sensing's short lookup gives the same PRO2 and confidence, and the same absences.
  const auto short_lookup = lut.camera_pro2(1, 7, 5);
  ASSERT_TRUE(short_lookup);
  EXPECT_EQ(short_lookup->pro2, c->pro2);
  EXPECT_EQ(short_lookup->confidence, c->confidence);
  EXPECT_FALSE(lut.camera_pro2(1, 2, 5));
  EXPECT_FALSE(lut.camera_pro2(1, 16, 5));
  EXPECT_FALSE(lut.camera_pro2(2, 7, 5));
  const auto p = lut.projector(10, 3);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->gfx3, Eigen::Vector3f(10, 3, 310));
  EXPECT_NEAR((p->normal - Eigen::Vector3f(0, 0.6f, -0.8f)).norm(), 0, 1e-4);
  ASSERT_TRUE(p->cam2[0] && p->cam2[1]);
  EXPECT_NEAR((*p->cam2[0] - Eigen::Vector2f(5, 1.5f)).norm(), 0, 1.0f / 64);
  EXPECT_NEAR((*p->cam2[1] - Eigen::Vector2f(2.5f, 3)).norm(), 0, 1.0f / 64);
  const auto right = lut.projector(20, 10);
  ASSERT_TRUE(right);
  EXPECT_FALSE(right->cam2[0]);  // camera 0 does not see the right half
  EXPECT_FALSE(right->cam2[1]);
  EXPECT_FALSE(lut.projector(0, 0));
}

TEST(LookupTable, InterpolatesWhereAllFourNeighboursHaveEntries) {
  const LookupTable lut = small_table();
  const auto mid = lut.projector_at({10.5, 3.25});
  ASSERT_TRUE(mid);
  EXPECT_NEAR((mid->gfx3 - Eigen::Vector3f(10.5f, 3.25f, 310.5f)).norm(), 0, 1e-4);
  ASSERT_TRUE(mid->cam2[0]);
  EXPECT_NEAR((*mid->cam2[0] - Eigen::Vector2f(5.25f, 1.625f)).norm(), 0, 1.0f / 32);
  // Across camera 0's edge (x 15 to 16) its pixel is not interpolated; the point is.
  const auto edge = lut.projector_at({15.5, 3.0});
  ASSERT_TRUE(edge);
  EXPECT_FALSE(edge->cam2[0]);
  EXPECT_NEAR(edge->gfx3.x(), 15.5f, 1e-4f);
  // At the table's edge, with a neighbour missing: the nearest pixel's entry.
  const auto corner = lut.camera_at(0, {12.4, 9.2});
  ASSERT_TRUE(corner);
  EXPECT_EQ(corner->gfx3, Eigen::Vector3f(12, 9, 312));
  EXPECT_EQ(corner->region, 1);
  EXPECT_FALSE(lut.camera_at(0, {12.6, 9.2}));  // nearest is (13, 9), which has no entry
  EXPECT_FALSE(lut.projector_at({-5.0, 3.0}));
  EXPECT_FALSE(lut.camera_at(0, {std::nan(""), 3.0}));
}

TEST(LookupTable, NearestFindsTheProjectorPixelOfAPoint) {
  const LookupTable lut = small_table();
  const auto found = lut.nearest({10.2f, 3.1f, 310.4f}, 2.0f);
  ASSERT_TRUE(found);
  EXPECT_EQ(found->pro2, Eigen::Vector2i(10, 3));
  EXPECT_NEAR(found->distance_mm, std::sqrt(0.04f + 0.01f + 0.16f), 1e-4f);
  EXPECT_FALSE(lut.nearest({10, 3, 200}, 2.0f));  // nothing within 2 mm
}

TEST(LookupTable, AssembleRefusesPixelsOutOfOrderOrOutside) {
  LutContents c = small_contents();
  std::swap(c.projector_samples[3], c.projector_samples[4]);
  auto r = LookupTable::assemble(c);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("out of order"), std::string::npos) << r.error().message;
  c = small_contents();
  c.camera_samples[0].emplace_back(16 * 12, CameraSample{});
  EXPECT_FALSE(LookupTable::assemble(c));
  c = small_contents();
  c.board_id = std::string(64, 'x');
  EXPECT_FALSE(LookupTable::assemble(c));
}

class LookupTableFile : public ::testing::Test {
 protected:
  void SetUp() override {
    const LookupTable lut = small_table();
    table_.assign(lut.bytes().begin(), lut.bytes().end());
  }
  void write(const std::vector<uint8_t>& bytes) { testing::write_file(file(), std::string(bytes.begin(), bytes.end())); }
  std::filesystem::path file() const { return dir_ / "lut.bin"; }
  std::vector<uint8_t> table_;
  testing::TempDir dir_;
};

void expect_error(const Result<LookupTable>& r, const std::string& part) {
  ASSERT_FALSE(r) << "loaded, but should have failed with: " << part;
  EXPECT_NE(r.error().message.find(part), std::string::npos) << r.error().message;
}

TEST_F(LookupTableFile, RoundTripsThroughTheFile) {
  const LookupTable lut = small_table();
  ASSERT_TRUE(lut.write(file()));
  auto loaded = LookupTable::load(file(), {"test-board", 2});
  ASSERT_TRUE(loaded) << loaded.error().message;
  ASSERT_TRUE(std::equal(loaded->bytes().begin(), loaded->bytes().end(), lut.bytes().begin(), lut.bytes().end()));
  EXPECT_EQ(loaded->projector(10, 3)->gfx3, lut.projector(10, 3)->gfx3);
}

TEST_F(LookupTableFile, RejectsATruncatedFile) {
  write({table_.begin(), table_.begin() + static_cast<long>(table_.size() / 2)});
  expect_error(LookupTable::load(file()), "truncated");
  write({table_.begin(), table_.begin() + 100});
  expect_error(LookupTable::load(file()), "too short");
  write({});
  expect_error(LookupTable::load(file()), "empty");
}

TEST_F(LookupTableFile, RejectsAFlippedByte) {
  for (size_t at : {size_t{300}, table_.size() / 3, table_.size() - 5}) {
    std::vector<uint8_t> bytes = table_;
    bytes[at] ^= 0x10;
    write(bytes);
    expect_error(LookupTable::load(file()), "checksum mismatch");
  }
}

TEST_F(LookupTableFile, RejectsAnotherVersion) {
  std::vector<uint8_t> bytes = table_;
  bytes[8] = 7;  // the version field follows the 8-byte magic
  write(bytes);
  expect_error(LookupTable::load(file()), "format version 7");
}

TEST_F(LookupTableFile, RejectsAnotherBoardOrCameraCount) {
  write(table_);
  expect_error(LookupTable::load(file(), {"sim-igea", -1}), "made for board \"test-board\", not \"sim-igea\"");
  expect_error(LookupTable::load(file(), {"", 4}), "has 2 cameras but the board has 4");
  expect_error(LookupTable::load(dir_ / "missing.bin"), "cannot open");
  expect_error(LookupTable::load(dir_.path()), "not a regular file");
}

TEST_F(LookupTableFile, RejectsTextAndSurvivesRandomDamage) {
  const std::string text = "{\"not\": \"a lookup table\"}";
  expect_error(LookupTable::parse({reinterpret_cast<const uint8_t*>(text.data()), text.size()}, "text"), "too short");
  // Random damage, as the fuzzer does for longer (docs/lut.md): every result is an error or
  // a table whose queries stay in bounds.
  std::mt19937 rng(5);
  int loaded = 0;
  for (int round = 0; round < 1000; ++round) {
    std::vector<uint8_t> bytes = table_;
    if (round % 3 == 0) bytes.resize(std::uniform_int_distribution<size_t>(0, bytes.size())(rng));
    for (int i = 0; i < 1 + round % 4 && !bytes.empty(); ++i) {
      bytes[std::uniform_int_distribution<size_t>(0, bytes.size() - 1)(rng)] ^= static_cast<uint8_t>(1 + rng() % 255);
    }
    if (LookupTable::parse(bytes, "damaged")) ++loaded;
  }
  EXPECT_EQ(loaded, 0);  // the checksum catches every change
  // The same damage with the checksum made to match: the layout checks must refuse what
  // would read out of bounds, and whatever loads must answer in bounds.
  int refused = 0;
  for (int round = 0; round < 1000; ++round) {
    std::vector<uint8_t> bytes = table_;
    if (round % 3 == 0) bytes.resize(std::uniform_int_distribution<size_t>(0, bytes.size())(rng));
    for (int i = 0; i < 1 + round % 4 && !bytes.empty(); ++i) {
      // The header and the first section's bitmap and rank table, where the layout lives.
      bytes[std::uniform_int_distribution<size_t>(0, std::min<size_t>(bytes.size() - 1, 600))(rng)] ^=
          static_cast<uint8_t>(1 + rng() % 255);
    }
    auto r = LookupTable::parse(with_matching_checksum(bytes), "damaged");
    if (!r) {
      ++refused;
      continue;
    }
    for (int y = -1; y <= r->projector_size().height; ++y) {
      for (int x = -1; x <= r->projector_size().width; ++x) (void)r->projector_at({x + 0.5, y + 0.5});
    }
    for (int c = 0; c < r->camera_count(); ++c) (void)r->camera_at(c, {8.5, 6.5});
    (void)r->nearest({10, 3, 310}, 3.0f);
  }
  EXPECT_GT(refused, 500);
}

}  // namespace
}  // namespace touchshell
