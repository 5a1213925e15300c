// Every saved input of every parser's fuzz corpus, replayed in the regular build (with the
// sanitizers when TOUCHSHELL_SANITIZE is set): a crash, a hang or an escaped exception
// fails here. Each corpus must hold inputs its parser accepts and inputs it refuses, so that
// both paths run.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include "parser_targets.h"
#include "test_support.h"

namespace touchshell::fuzz {
namespace {

std::vector<uint8_t> bytes_of(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

class FuzzCorpus : public ::testing::TestWithParam<Target> {};

TEST_P(FuzzCorpus, EverySavedInputIsAnsweredAndBothKindsAreThere) {
  const Target target = GetParam();
  const auto folder = testing::source_dir() / "tests/fuzz/corpus" / target.name;
  ASSERT_TRUE(std::filesystem::is_directory(folder)) << folder << " is missing";
  int accepted = 0, refused = 0;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    if (!entry.is_regular_file()) continue;
    const auto bytes = bytes_of(entry.path());
    const bool ok = target.run(bytes.data(), bytes.size());
    (ok ? accepted : refused) += 1;
  }
  EXPECT_GE(accepted, 1) << target.name << ": no input in " << folder << " is accepted";
  EXPECT_GE(refused, 1) << target.name << ": no input in " << folder << " is refused";
  std::cout << target.name << ": " << accepted << " accepted, " << refused << " refused\n";
}

INSTANTIATE_TEST_SUITE_P(Parsers, FuzzCorpus, ::testing::ValuesIn(targets().begin(), targets().end()),
                         [](const ::testing::TestParamInfo<Target>& p) { return std::string(p.param.name); });

}  // namespace
}  // namespace touchshell::fuzz
