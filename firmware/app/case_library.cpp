#include "touchshell/app/case_library.h"

#include <fmt/format.h>

#include <algorithm>

#include "touchshell/web/static_files.h"

namespace touchshell::app {

std::filesystem::path default_cases_dir() {
  std::error_code ec;
  const std::filesystem::path installed = "/usr/share/touchshell/cases";
  if (std::filesystem::is_directory(installed, ec)) return installed;
  return TOUCHSHELL_SOURCE_CASES_DIR;
}

Result<patient::Case> read_case_file(const std::filesystem::path& file) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(file, ec);
  if (!ec && size > 1'000'000) return make_error(fmt::format("{}: larger than 1 MB; a case is a few kB", file.string()));
  auto text = web::read_whole_file(file);
  if (!text) return text.error();
  return patient::case_from_json(*text, file.stem().string(), file.string());
}

Result<CaseLibrary> read_case_library(const std::filesystem::path& dir) {
  std::error_code ec;
  std::vector<std::filesystem::path> files;
  for (auto it = std::filesystem::directory_iterator(dir, ec); !ec && it != std::filesystem::directory_iterator(); it.increment(ec)) {
    if (it->path().extension() == ".json") files.push_back(it->path());
  }
  if (ec) return make_error(fmt::format("{}: cannot list the cases: {}", dir.string(), ec.message()));
  std::sort(files.begin(), files.end());
  CaseLibrary library;
  for (const auto& f : files) {
    auto c = read_case_file(f);
    if (c) {
      library.cases.push_back(std::move(*c));
    } else {
      library.problems.push_back(c.error().message);
    }
  }
  return library;
}

}  // namespace touchshell::app
