#include "touchshell/core/lookup_table.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstddef>
#include <cstring>
#include <mutex>
#include <unordered_map>

#include "touchshell/core/atomic_file.h"
#include "touchshell/core/log.h"

namespace touchshell {
namespace {

spdlog::logger& logger() {
  static spdlog::logger& l = log::category("lut");
  return l;
}

// The file layout (docs/lut.md). Little-endian, as every machine the box runs on is; a
// big-endian reader would fail the magic check, not misread.
constexpr char kMagic[8] = {'T', 'S', 'L', 'U', 'T', '\r', '\n', 0x1a};
constexpr int kSections = kMaxLutCameras + 1;  // the cameras, then the projector
constexpr int kProjectorSection = kMaxLutCameras;
constexpr uint16_t kNoPixel = 0xffff;
constexpr int kIdBytes = 64;
constexpr int kMaxSide = 16384;

struct SectionRecord {
  uint64_t offset;   // from the start of the file, 8-aligned
  uint64_t words;    // 64-bit words of the validity bitmap: ceil(width * height / 64)
  uint64_t entries;  // pixels with an entry: the bitmap's population count
};

struct FileHeader {
  char magic[8];
  uint32_t version;
  uint32_t header_bytes;
  uint64_t file_bytes;
  uint32_t crc32;  // of the whole file with this field zero
  uint32_t camera_count;
  uint32_t projector_width, projector_height;
  uint32_t camera_width[kMaxLutCameras], camera_height[kMaxLutCameras];
  uint32_t pro2_subpixel_bits, cam2_subpixel_bits;
  char board_id[kIdBytes];
  char calibration_id[kIdBytes];
  SectionRecord sections[kSections];
};
static_assert(sizeof(FileHeader) == 456);

struct CameraRecord {
  float gfx3[3];
  int16_t normal[3];     // unit vector * 32767
  uint16_t confidence;   // * 65535
  uint16_t pro2[2];      // (pixel + 0.5) * 2^pro2_subpixel_bits
  uint8_t region;
  uint8_t reserved[3];
};
static_assert(sizeof(CameraRecord) == 28);

struct ProjectorRecord {
  float gfx3[3];
  int16_t normal[3];
  uint8_t region;
  uint8_t reserved;
};
static_assert(sizeof(ProjectorRecord) == 20);
// After the projector's records: camera_count x 2 uint16 per entry, (pixel + 0.5) *
// 2^cam2_subpixel_bits, kNoPixel where that camera does not see the point.

size_t align8(size_t n) { return (n + 7) & ~size_t{7}; }

// The finest fixed-point step that keeps (side + 0.5) * 2^bits below kNoPixel.
uint32_t subpixel_bits(int largest_side) {
  uint32_t bits = 0;
  while (bits < 8 && (static_cast<double>(largest_side) + 1) * std::pow(2.0, bits + 1) < kNoPixel) ++bits;
  return bits;
}

uint16_t encode_pixel(float p, uint32_t bits) {
  return static_cast<uint16_t>(std::lround((p + 0.5f) * static_cast<float>(1u << bits)));
}
float decode_pixel(uint16_t v, uint32_t bits) { return static_cast<float>(v) / static_cast<float>(1u << bits) - 0.5f; }
int16_t encode_unit(float v) { return static_cast<int16_t>(std::lround(std::clamp(v, -1.0f, 1.0f) * 32767.0f)); }
Eigen::Vector3f decode_normal(const int16_t n[3]) {
  const Eigen::Vector3f v(n[0] / 32767.0f, n[1] / 32767.0f, n[2] / 32767.0f);
  const float length = v.norm();
  return length > 0 ? Eigen::Vector3f(v / length) : v;
}

uint32_t file_crc(std::span<const uint8_t> bytes) {
  uLong crc = crc32(0L, Z_NULL, 0);
  FileHeader h;
  std::memcpy(&h, bytes.data(), sizeof h);
  h.crc32 = 0;
  crc = crc32(crc, reinterpret_cast<const Bytef*>(&h), sizeof h);
  // zlib takes the length as uInt: feed large payloads in pieces.
  for (size_t at = sizeof h; at < bytes.size();) {
    const size_t n = std::min<size_t>(bytes.size() - at, size_t{1} << 30);
    crc = crc32(crc, bytes.data() + at, static_cast<uInt>(n));
    at += n;
  }
  return static_cast<uint32_t>(crc);
}

}  // namespace

std::vector<uint8_t> with_matching_checksum(std::span<const uint8_t> bytes) {
  std::vector<uint8_t> out(bytes.begin(), bytes.end());
  if (out.size() < sizeof(FileHeader)) return out;
  const uint32_t crc = file_crc(out);
  std::memcpy(out.data() + offsetof(FileHeader, crc32), &crc, sizeof crc);
  return out;
}

struct LookupTable::Impl {
  // Either owned bytes or a read-only mapping of the file.
  std::vector<uint8_t> owned;
  const uint8_t* data = nullptr;
  size_t size = 0;
  void* mapping = nullptr;

  FileHeader header{};
  struct Section {
    int width = 0, height = 0;
    const uint64_t* bitmap = nullptr;
    const uint32_t* rank = nullptr;
    const uint8_t* records = nullptr;
    const uint16_t* cam2 = nullptr;  // projector only
    size_t entries = 0;
  };
  std::array<Section, kSections> sections;

  mutable std::once_flag index_once;
  mutable float cell_mm = 2.0f;
  mutable std::unordered_map<uint64_t, std::pair<uint32_t, uint32_t>> cells;  // key -> [begin, end) in order
  mutable std::vector<uint32_t> order;  // projector pixel indices sorted by cell

  ~Impl() {
    if (mapping != nullptr) munmap(mapping, size);
  }

  // The record index of pixel (x, y), or -1 without an entry.
  int64_t index(int s, int x, int y) const {
    const Section& sec = sections[static_cast<size_t>(s)];
    if (x < 0 || y < 0 || x >= sec.width || y >= sec.height) return -1;
    const uint64_t bit = static_cast<uint64_t>(y) * static_cast<uint64_t>(sec.width) + static_cast<uint64_t>(x);
    const uint64_t word = sec.bitmap[bit >> 6];
    const uint64_t mask = uint64_t{1} << (bit & 63);
    if ((word & mask) == 0) return -1;
    return static_cast<int64_t>(sec.rank[bit >> 6]) + std::popcount(word & (mask - 1));
  }

  CameraSample camera_sample(int s, int64_t i) const {
    CameraRecord r;
    std::memcpy(&r, sections[static_cast<size_t>(s)].records + static_cast<size_t>(i) * sizeof r, sizeof r);
    CameraSample out;
    out.gfx3 = {r.gfx3[0], r.gfx3[1], r.gfx3[2]};
    out.normal = decode_normal(r.normal);
    out.confidence = r.confidence / 65535.0f;
    out.pro2 = {decode_pixel(r.pro2[0], header.pro2_subpixel_bits), decode_pixel(r.pro2[1], header.pro2_subpixel_bits)};
    out.region = r.region;
    return out;
  }

  ProjectorSample projector_sample(int64_t i) const {
    const Section& sec = sections[kProjectorSection];
    ProjectorRecord r;
    std::memcpy(&r, sec.records + static_cast<size_t>(i) * sizeof r, sizeof r);
    ProjectorSample out;
    out.gfx3 = {r.gfx3[0], r.gfx3[1], r.gfx3[2]};
    out.normal = decode_normal(r.normal);
    out.region = r.region;
    const uint16_t* c = sec.cam2 + static_cast<size_t>(i) * header.camera_count * 2;
    for (uint32_t k = 0; k < header.camera_count; ++k) {
      if (c[2 * k] != kNoPixel) {
        out.cam2[k] = Eigen::Vector2f(decode_pixel(c[2 * k], header.cam2_subpixel_bits),
                                      decode_pixel(c[2 * k + 1], header.cam2_subpixel_bits));
      }
    }
    return out;
  }

  static uint64_t cell_key(int x, int y, int z) {
    return (static_cast<uint64_t>(static_cast<uint32_t>(x) & 0x1fffff) << 42) |
           (static_cast<uint64_t>(static_cast<uint32_t>(y) & 0x1fffff) << 21) |
           (static_cast<uint64_t>(static_cast<uint32_t>(z) & 0x1fffff));
  }

  void build_index() const {
    const Section& sec = sections[kProjectorSection];
    std::vector<std::pair<uint64_t, uint32_t>> keyed;
    keyed.reserve(sec.entries);
    for (int y = 0; y < sec.height; ++y) {
      for (int x = 0; x < sec.width; ++x) {
        const int64_t i = index(kProjectorSection, x, y);
        if (i < 0) continue;
        const ProjectorSample s = projector_sample(i);
        const Eigen::Vector3i c = (s.gfx3 / cell_mm).array().floor().cast<int>();
        keyed.emplace_back(cell_key(c.x(), c.y(), c.z()), static_cast<uint32_t>(y * sec.width + x));
      }
    }
    std::sort(keyed.begin(), keyed.end());
    order.resize(keyed.size());
    for (size_t i = 0; i < keyed.size(); ++i) {
      order[i] = keyed[i].second;
      auto [it, inserted] = cells.try_emplace(keyed[i].first, static_cast<uint32_t>(i), static_cast<uint32_t>(i + 1));
      if (!inserted) it->second.second = static_cast<uint32_t>(i + 1);
    }
  }
};

LookupTable::LookupTable(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
LookupTable::LookupTable(LookupTable&&) noexcept = default;
LookupTable& LookupTable::operator=(LookupTable&&) noexcept = default;
LookupTable::~LookupTable() = default;

namespace {

Result<std::unique_ptr<LookupTable::Impl>> check_layout(std::unique_ptr<LookupTable::Impl> impl, const std::string& name,
                                                        const LutExpectation& expect);

}  // namespace

Result<LookupTable> LookupTable::assemble(const LutContents& in) {
  const size_t cameras = in.cameras.size();
  if (cameras < 1 || cameras > kMaxLutCameras || in.camera_samples.size() != cameras) {
    return make_error(fmt::format("lut: {} cameras; 1 to {} are supported, each with its samples", cameras, kMaxLutCameras));
  }
  if (in.board_id.size() >= kIdBytes || in.calibration_id.size() >= kIdBytes) {
    return make_error(fmt::format("lut: board and calibration IDs must be shorter than {} bytes", kIdBytes));
  }
  auto side_ok = [](ImageSize s) { return s.width >= 1 && s.height >= 1 && s.width <= kMaxSide && s.height <= kMaxSide; };
  if (!side_ok(in.projector)) return make_error("lut: projector size out of range");
  int largest_camera_side = 0;
  for (const auto& c : in.cameras) {
    if (!side_ok(c)) return make_error("lut: camera size out of range");
    largest_camera_side = std::max({largest_camera_side, c.width, c.height});
  }
  const uint32_t pro2_bits = subpixel_bits(std::max(in.projector.width, in.projector.height));
  const uint32_t cam2_bits = subpixel_bits(largest_camera_side);

  // Pixel indices in increasing order and inside the image become the bitmap.
  auto bitmap_of = [](ImageSize size, const auto& samples, const char* what) -> Result<std::vector<uint64_t>> {
    const uint64_t pixels = static_cast<uint64_t>(size.width) * static_cast<uint64_t>(size.height);
    std::vector<uint64_t> bits((pixels + 63) / 64, 0);
    int64_t previous = -1;
    for (const auto& [pixel, sample] : samples) {
      if (pixel >= pixels || static_cast<int64_t>(pixel) <= previous) {
        return make_error(fmt::format("lut: {} pixel {} is out of order or outside the image", what, pixel));
      }
      previous = pixel;
      bits[pixel >> 6] |= uint64_t{1} << (pixel & 63);
    }
    return bits;
  };
  auto encode_camera = [&](const CameraSample& c) {
    CameraRecord r{};
    for (int k = 0; k < 3; ++k) {
      r.gfx3[k] = c.gfx3[k];
      r.normal[k] = encode_unit(c.normal[k]);
    }
    r.confidence = static_cast<uint16_t>(std::lround(std::clamp(c.confidence, 0.0f, 1.0f) * 65535.0f));
    r.pro2[0] = encode_pixel(std::clamp(c.pro2.x(), -0.5f, static_cast<float>(in.projector.width) - 0.5f), pro2_bits);
    r.pro2[1] = encode_pixel(std::clamp(c.pro2.y(), -0.5f, static_cast<float>(in.projector.height) - 0.5f), pro2_bits);
    r.region = c.region;
    return r;
  };

  FileHeader h{};
  std::memcpy(h.magic, kMagic, sizeof kMagic);
  h.version = kLutVersion;
  h.header_bytes = sizeof(FileHeader);
  h.camera_count = static_cast<uint32_t>(cameras);
  h.projector_width = static_cast<uint32_t>(in.projector.width);
  h.projector_height = static_cast<uint32_t>(in.projector.height);
  for (size_t c = 0; c < cameras; ++c) {
    h.camera_width[c] = static_cast<uint32_t>(in.cameras[c].width);
    h.camera_height[c] = static_cast<uint32_t>(in.cameras[c].height);
  }
  h.pro2_subpixel_bits = pro2_bits;
  h.cam2_subpixel_bits = cam2_bits;
  std::strncpy(h.board_id, in.board_id.c_str(), kIdBytes - 1);
  std::strncpy(h.calibration_id, in.calibration_id.c_str(), kIdBytes - 1);

  std::vector<std::vector<uint64_t>> bitmaps(kSections);
  for (size_t c = 0; c < cameras; ++c) {
    auto b = bitmap_of(in.cameras[c], in.camera_samples[c], "camera");
    if (!b) return b.error();
    bitmaps[c] = std::move(*b);
  }
  {
    auto b = bitmap_of(in.projector, in.projector_samples, "projector");
    if (!b) return b.error();
    bitmaps[kProjectorSection] = std::move(*b);
  }
  size_t at = align8(sizeof(FileHeader));
  std::vector<int> used;
  for (size_t c = 0; c < cameras; ++c) used.push_back(static_cast<int>(c));
  used.push_back(kProjectorSection);
  for (int s : used) {
    const size_t words = bitmaps[static_cast<size_t>(s)].size();
    const size_t entries = s == kProjectorSection ? in.projector_samples.size() : in.camera_samples[static_cast<size_t>(s)].size();
    h.sections[s] = {at, words, entries};
    at += words * 8 + align8(words * 4);
    at += s == kProjectorSection ? align8(entries * sizeof(ProjectorRecord)) + align8(entries * cameras * 4)
                                 : align8(entries * sizeof(CameraRecord));
  }
  h.file_bytes = at;
  auto impl = std::make_unique<Impl>();
  impl->owned.assign(at, 0);
  uint8_t* out = impl->owned.data();
  for (int s : used) {
    const auto& bits = bitmaps[static_cast<size_t>(s)];
    uint8_t* p = out + h.sections[s].offset;
    std::memcpy(p, bits.data(), bits.size() * 8);
    p += bits.size() * 8;
    uint32_t total = 0;
    for (size_t w = 0; w < bits.size(); ++w) {
      std::memcpy(p + 4 * w, &total, 4);
      total += static_cast<uint32_t>(std::popcount(bits[w]));
    }
    p += align8(bits.size() * 4);
    if (s == kProjectorSection) {
      uint8_t* cam2 = p + align8(in.projector_samples.size() * sizeof(ProjectorRecord));
      for (size_t i = 0; i < in.projector_samples.size(); ++i) {
        const ProjectorSample& ps = in.projector_samples[i].second;
        ProjectorRecord r{};
        for (int k = 0; k < 3; ++k) {
          r.gfx3[k] = ps.gfx3[k];
          r.normal[k] = encode_unit(ps.normal[k]);
        }
        r.region = ps.region;
        std::memcpy(p + i * sizeof r, &r, sizeof r);
        for (size_t c = 0; c < cameras; ++c) {
          uint16_t xy[2] = {kNoPixel, kNoPixel};
          if (const auto& px = ps.cam2[c]) {
            xy[0] = encode_pixel(std::clamp(px->x(), -0.5f, static_cast<float>(in.cameras[c].width) - 0.5f), cam2_bits);
            xy[1] = encode_pixel(std::clamp(px->y(), -0.5f, static_cast<float>(in.cameras[c].height) - 0.5f), cam2_bits);
          }
          std::memcpy(cam2 + (i * cameras + c) * 4, xy, 4);
        }
      }
    } else {
      const auto& samples = in.camera_samples[static_cast<size_t>(s)];
      for (size_t i = 0; i < samples.size(); ++i) {
        const CameraRecord r = encode_camera(samples[i].second);
        std::memcpy(p + i * sizeof r, &r, sizeof r);
      }
    }
  }
  std::memcpy(out, &h, sizeof h);
  h.crc32 = file_crc({out, at});
  std::memcpy(out, &h, sizeof h);
  impl->data = impl->owned.data();
  impl->size = impl->owned.size();
  auto checked = check_layout(std::move(impl), "lut (assembled)", {});
  if (!checked) return checked.error();
  return LookupTable(std::move(*checked));
}

namespace {

Result<std::unique_ptr<LookupTable::Impl>> check_layout(std::unique_ptr<LookupTable::Impl> impl, const std::string& name,
                                                        const LutExpectation& expect) {
  using Impl = LookupTable::Impl;
  const uint8_t* d = impl->data;
  const size_t size = impl->size;
  auto fail = [&](const std::string& what) { return make_error(fmt::format("{}: {}", name, what)); };
  if (size < sizeof(FileHeader)) {
    return fail(fmt::format("{} bytes is too short for a lookup table (truncated?); the header alone is {}", size,
                            sizeof(FileHeader)));
  }
  FileHeader h;
  std::memcpy(&h, d, sizeof h);
  if (std::memcmp(h.magic, kMagic, sizeof kMagic) != 0) return fail("not a touchshell lookup table (wrong magic)");
  if (h.version != kLutVersion) {
    return fail(fmt::format("format version {}, but this build reads version {}; recalibrate or update", h.version,
                            kLutVersion));
  }
  if (h.header_bytes != sizeof(FileHeader)) return fail(fmt::format("header size {} is not {}", h.header_bytes, sizeof(FileHeader)));
  if (h.file_bytes != size) {
    return fail(fmt::format("the header says {} bytes but the file has {} (truncated or appended to)", h.file_bytes, size));
  }
  if (file_crc({d, size}) != h.crc32) return fail("checksum mismatch: the file is corrupt");
  if (h.board_id[kIdBytes - 1] != 0 || h.calibration_id[kIdBytes - 1] != 0) return fail("an ID is not terminated");
  if (h.camera_count < 1 || h.camera_count > kMaxLutCameras) return fail(fmt::format("{} cameras is out of range", h.camera_count));
  if (!expect.board_id.empty() && expect.board_id != h.board_id) {
    return fail(fmt::format("made for board \"{}\", not \"{}\"; recalibrate this board", h.board_id, expect.board_id));
  }
  if (expect.cameras >= 0 && static_cast<uint32_t>(expect.cameras) != h.camera_count) {
    return fail(fmt::format("has {} cameras but the board has {}", h.camera_count, expect.cameras));
  }
  if (h.pro2_subpixel_bits > 8 || h.cam2_subpixel_bits > 8) return fail("sub-pixel bits out of range");
  size_t expected_offset = align8(sizeof(FileHeader));
  for (int s = 0; s < kSections; ++s) {
    const bool used = s == kProjectorSection || s < static_cast<int>(h.camera_count);
    const uint32_t w = s == kProjectorSection ? h.projector_width : h.camera_width[s];
    const uint32_t ht = s == kProjectorSection ? h.projector_height : h.camera_height[s];
    const SectionRecord& r = h.sections[s];
    if (!used) {
      if (r.offset != 0 || r.words != 0 || r.entries != 0 || w != 0 || ht != 0) return fail(fmt::format("section {} should be empty", s));
      continue;
    }
    if (w < 1 || ht < 1 || w > kMaxSide || ht > kMaxSide) return fail(fmt::format("section {}: size {}x{} out of range", s, w, ht));
    const uint64_t pixels = uint64_t{w} * ht;
    if (r.words != (pixels + 63) / 64) return fail(fmt::format("section {}: bitmap size does not match {}x{}", s, w, ht));
    if (r.entries > pixels) return fail(fmt::format("section {}: more entries than pixels", s));
    if (r.offset != expected_offset) return fail(fmt::format("section {}: offset {} where {} was expected", s, r.offset, expected_offset));
    size_t n = r.words * 8 + align8(r.words * 4);
    n += s == kProjectorSection ? align8(r.entries * sizeof(ProjectorRecord)) + align8(r.entries * h.camera_count * 4)
                                : align8(r.entries * sizeof(CameraRecord));
    if (r.offset + n > size) return fail(fmt::format("section {} runs past the end of the file", s));
    Impl::Section& sec = impl->sections[static_cast<size_t>(s)];
    sec.width = static_cast<int>(w);
    sec.height = static_cast<int>(ht);
    sec.bitmap = reinterpret_cast<const uint64_t*>(d + r.offset);
    sec.rank = reinterpret_cast<const uint32_t*>(d + r.offset + r.words * 8);
    sec.records = d + r.offset + r.words * 8 + align8(r.words * 4);
    if (s == kProjectorSection) {
      sec.cam2 = reinterpret_cast<const uint16_t*>(sec.records + align8(r.entries * sizeof(ProjectorRecord)));
    }
    sec.entries = r.entries;
    // The rank table must count the bitmap, and no bit may lie past the last pixel: then
    // every index a query computes is in range.
    uint64_t total = 0;
    for (uint64_t i = 0; i < r.words; ++i) {
      if (sec.rank[i] != total) return fail(fmt::format("section {}: rank table inconsistent", s));
      total += static_cast<uint64_t>(std::popcount(sec.bitmap[i]));
    }
    if (total != r.entries) return fail(fmt::format("section {}: {} pixels marked but {} entries", s, total, r.entries));
    if (pixels % 64 != 0 && (sec.bitmap[r.words - 1] >> (pixels % 64)) != 0) {
      return fail(fmt::format("section {}: bits past the last pixel", s));
    }
    expected_offset = r.offset + n;
  }
  if (expected_offset != size) return fail("bytes after the last section");
  impl->header = h;
  return impl;
}

}  // namespace

Result<LookupTable> LookupTable::parse(std::span<const uint8_t> bytes, const std::string& name, const LutExpectation& expect) {
  auto impl = std::make_unique<Impl>();
  // Copied into 8-aligned storage: the sections are read in place as arrays.
  impl->owned.assign(bytes.begin(), bytes.end());
  impl->data = impl->owned.data();
  impl->size = impl->owned.size();
  auto checked = check_layout(std::move(impl), name, expect);
  if (!checked) return checked.error();
  return LookupTable(std::move(*checked));
}

Result<LookupTable> LookupTable::load(const std::filesystem::path& file, const LutExpectation& expect) {
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return make_error(fmt::format("{}: cannot open: {}", file.string(), std::strerror(errno)));
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int e = errno;
    ::close(fd);
    return make_error(fmt::format("{}: cannot stat: {}", file.string(), std::strerror(e)));
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    return make_error(fmt::format("{}: not a regular file", file.string()));
  }
  auto impl = std::make_unique<Impl>();
  impl->size = static_cast<size_t>(st.st_size);
  if (impl->size == 0) {
    ::close(fd);
    return make_error(fmt::format("{}: the file is empty", file.string()));
  }
  void* m = ::mmap(nullptr, impl->size, PROT_READ, MAP_PRIVATE, fd, 0);
  ::close(fd);
  if (m == MAP_FAILED) return make_error(fmt::format("{}: cannot map: {}", file.string(), std::strerror(errno)));
  impl->mapping = m;
  impl->data = static_cast<const uint8_t*>(m);
  auto checked = check_layout(std::move(impl), file.string(), expect);
  if (!checked) return checked.error();
  logger().debug("{}: loaded, board \"{}\", {} bytes", file.string(), (*checked)->header.board_id, (*checked)->size);
  return LookupTable(std::move(*checked));
}

Status LookupTable::write(const std::filesystem::path& file) const {
  return write_file_atomically(file, std::string_view(reinterpret_cast<const char*>(impl_->data), impl_->size));
}

std::span<const uint8_t> LookupTable::bytes() const { return {impl_->data, impl_->size}; }
int LookupTable::camera_count() const { return static_cast<int>(impl_->header.camera_count); }
uint32_t LookupTable::pro2_subpixel_bits() const { return impl_->header.pro2_subpixel_bits; }
ImageSize LookupTable::camera_size(int c) const {
  if (c < 0 || c >= camera_count()) return {};
  return {impl_->sections[static_cast<size_t>(c)].width, impl_->sections[static_cast<size_t>(c)].height};
}
ImageSize LookupTable::projector_size() const {
  return {impl_->sections[kProjectorSection].width, impl_->sections[kProjectorSection].height};
}
std::string LookupTable::board_id() const { return impl_->header.board_id; }
std::string LookupTable::calibration_id() const { return impl_->header.calibration_id; }
size_t LookupTable::camera_entries(int c) const {
  return c >= 0 && c < camera_count() ? impl_->sections[static_cast<size_t>(c)].entries : 0;
}
size_t LookupTable::projector_entries() const { return impl_->sections[kProjectorSection].entries; }

std::optional<CameraSample> LookupTable::camera(int c, int x, int y) const {
  if (c < 0 || c >= camera_count()) return std::nullopt;
  const int64_t i = impl_->index(c, x, y);
  if (i < 0) return std::nullopt;
  return impl_->camera_sample(c, i);
}

std::optional<CameraPro2> LookupTable::camera_pro2(int c, int x, int y) const {
  if (c < 0 || c >= camera_count()) return std::nullopt;
  const int64_t i = impl_->index(c, x, y);
  if (i < 0) return std::nullopt;
  const uint8_t* record = impl_->sections[static_cast<size_t>(c)].records + static_cast<size_t>(i) * sizeof(CameraRecord);
  uint16_t confidence = 0, pro2[2] = {0, 0};
  std::memcpy(&confidence, record + offsetof(CameraRecord, confidence), sizeof confidence);
  std::memcpy(pro2, record + offsetof(CameraRecord, pro2), sizeof pro2);
  const uint32_t bits = impl_->header.pro2_subpixel_bits;
  return CameraPro2{{decode_pixel(pro2[0], bits), decode_pixel(pro2[1], bits)}, confidence / 65535.0f};
}

std::optional<ProjectorSample> LookupTable::projector(int x, int y) const {
  const int64_t i = impl_->index(kProjectorSection, x, y);
  if (i < 0) return std::nullopt;
  return impl_->projector_sample(i);
}

namespace {

template <typename Sample, typename Get, typename Blend>
std::optional<Sample> bilinear(const Eigen::Vector2d& pixel, Get get, Blend blend) {
  if (!pixel.allFinite()) return std::nullopt;
  const double fx = std::floor(pixel.x()), fy = std::floor(pixel.y());
  if (std::abs(fx) > kMaxSide || std::abs(fy) > kMaxSide) return std::nullopt;
  const int x0 = static_cast<int>(fx), y0 = static_cast<int>(fy);
  const float ax = static_cast<float>(pixel.x() - fx), ay = static_cast<float>(pixel.y() - fy);
  const auto s00 = get(x0, y0), s10 = get(x0 + 1, y0), s01 = get(x0, y0 + 1), s11 = get(x0 + 1, y0 + 1);
  if (s00 && s10 && s01 && s11) {
    return blend({*s00, *s10, *s01, *s11}, {(1 - ax) * (1 - ay), ax * (1 - ay), (1 - ax) * ay, ax * ay});
  }
  return get(static_cast<int>(std::lround(pixel.x())), static_cast<int>(std::lround(pixel.y())));
}

}  // namespace

std::optional<CameraSample> LookupTable::camera_at(int c, const Eigen::Vector2d& pixel) const {
  return bilinear<CameraSample>(
      pixel, [&](int x, int y) { return camera(c, x, y); },
      [](const std::array<CameraSample, 4>& s, const std::array<float, 4>& w) {
        CameraSample out = s[0];
        out.gfx3.setZero();
        out.normal.setZero();
        out.pro2.setZero();
        out.confidence = 0;
        for (int i = 0; i < 4; ++i) {
          out.gfx3 += w[i] * s[i].gfx3;
          out.normal += w[i] * s[i].normal;
          out.pro2 += w[i] * s[i].pro2;
          out.confidence += w[i] * s[i].confidence;
        }
        out.normal.normalize();
        // The region is a label: take the heaviest neighbour's.
        out.region = s[static_cast<size_t>(std::max_element(w.begin(), w.end()) - w.begin())].region;
        return std::optional<CameraSample>(out);
      });
}

std::optional<ProjectorSample> LookupTable::projector_at(const Eigen::Vector2d& pixel) const {
  const int cameras = camera_count();
  return bilinear<ProjectorSample>(
      pixel, [&](int x, int y) { return projector(x, y); },
      [cameras](const std::array<ProjectorSample, 4>& s, const std::array<float, 4>& w) {
        ProjectorSample out;
        for (int i = 0; i < 4; ++i) {
          out.gfx3 += w[i] * s[i].gfx3;
          out.normal += w[i] * s[i].normal;
        }
        out.normal.normalize();
        out.region = s[static_cast<size_t>(std::max_element(w.begin(), w.end()) - w.begin())].region;
        // A camera's pixel is interpolated only where it sees all four neighbours.
        for (int c = 0; c < cameras; ++c) {
          const auto k = static_cast<size_t>(c);
          if (!(s[0].cam2[k] && s[1].cam2[k] && s[2].cam2[k] && s[3].cam2[k])) continue;
          Eigen::Vector2f p = Eigen::Vector2f::Zero();
          for (int i = 0; i < 4; ++i) p += w[i] * *s[i].cam2[k];
          out.cam2[k] = p;
        }
        return std::optional<ProjectorSample>(out);
      });
}

std::optional<NearestSample> LookupTable::nearest(const Eigen::Vector3f& gfx3, float max_distance_mm) const {
  if (!gfx3.allFinite() || !(max_distance_mm > 0)) return std::nullopt;
  std::call_once(impl_->index_once, [this] { impl_->build_index(); });
  const float cell = impl_->cell_mm;
  const int reach = static_cast<int>(std::ceil(max_distance_mm / cell));
  if (reach > 64) return std::nullopt;  // a search that wide is not what this index is for
  const Eigen::Vector3i c = (gfx3 / cell).array().floor().cast<int>();
  const int width = impl_->sections[kProjectorSection].width;
  std::optional<NearestSample> best;
  for (int dz = -reach; dz <= reach; ++dz) {
    for (int dy = -reach; dy <= reach; ++dy) {
      for (int dx = -reach; dx <= reach; ++dx) {
        auto it = impl_->cells.find(Impl::cell_key(c.x() + dx, c.y() + dy, c.z() + dz));
        if (it == impl_->cells.end()) continue;
        for (uint32_t k = it->second.first; k < it->second.second; ++k) {
          const uint32_t pixel = impl_->order[k];
          const int x = static_cast<int>(pixel % static_cast<uint32_t>(width)), y = static_cast<int>(pixel / static_cast<uint32_t>(width));
          const ProjectorSample s = *projector(x, y);
          const float d = (s.gfx3 - gfx3).norm();
          if (d <= max_distance_mm && (!best || d < best->distance_mm)) best = NearestSample{{x, y}, d, s};
        }
      }
    }
  }
  return best;
}

}  // namespace touchshell
