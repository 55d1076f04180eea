// Writing results so that an interrupted or failed run never leaves a truncated or
// half-updated file: each file goes to a temporary name beside its target and is
// renamed over it only when complete.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace ossicle {

// Writes all (path, content) pairs: first every temporary, then every rename. Throws
// std::runtime_error (and removes the temporaries) when any write fails.
void write_files_atomically(const std::vector<std::pair<std::string, std::string>>& files);

// Writes only the files whose content differs from what is on disk; returns how many.
int update_files(const std::vector<std::pair<std::string, std::string>>& files);

}  // namespace ossicle
