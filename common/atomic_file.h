// Writing a whole file so that a reader sees the old content or the new, never half of it:
// write a temporary file beside it, fsync, rename over the target, fsync the folder.
#pragma once

#include <filesystem>
#include <string_view>

#include "common/status.h"

namespace navmark::common {

Status WriteFileAtomically(const std::filesystem::path& path, std::string_view content);

}  // namespace navmark::common
