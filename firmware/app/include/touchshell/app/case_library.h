#pragma once
// The case files on the box: the shipped library (/usr/share/touchshell/cases when
// installed, else the source tree's cases/), read and checked. docs/cases.md is the format.

#include <filesystem>
#include <string>
#include <vector>

#include "touchshell/core/result.h"
#include "touchshell/patient/case.h"

namespace touchshell::app {

std::filesystem::path default_cases_dir();

// One case file: its id is the file's name without .json; errors name the file and the field.
Result<patient::Case> read_case_file(const std::filesystem::path& file);

struct CaseLibrary {
  std::vector<patient::Case> cases;   // by id
  std::vector<std::string> problems;  // the files that do not read, each with why
};
// Every *.json in `dir`. A folder that cannot be listed is an error; a bad file is a problem
// listed beside the good ones.
Result<CaseLibrary> read_case_library(const std::filesystem::path& dir);

}  // namespace touchshell::app
