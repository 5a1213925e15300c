#pragma once
// Writing files so that a crash or power loss leaves either the old file or the new one,
// never a torn one: write a temporary file beside the target, fsync it, rename it over the
// target, fsync the folder.

#include <filesystem>
#include <string_view>

#include "touchshell/core/result.h"

namespace touchshell {

Status write_file_atomically(const std::filesystem::path& path, std::string_view content);

}  // namespace touchshell
