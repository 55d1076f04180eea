// Writing a set of result files so that it appears whole or not at all.
//
// Every file of the set is first written into a staging directory beside its target
// (`<dir>/.ossicle-staging-<host>-<pid>-XXXXXX`, on the same file system, so the final
// moves are renames). Before anything is moved, every target is checked: a directory in
// the way, or a directory we cannot write in, fails the whole set with nothing moved.
// Then each file is renamed over its target; should a rename still fail, the ones already
// moved are rolled back (the previous versions, kept as hard links in the staging
// directory, are renamed back), so the targets hold the old set or the new one, never a
// mix. The staging directories are removed on success, on error and on exceptions (the
// destructor); one left by a killed process is named with its host and PID, and the next
// set staged in that directory removes it once that process is gone.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace ossicle {

class StagedFiles {
 public:
  StagedFiles() = default;
  StagedFiles(const StagedFiles&) = delete;
  StagedFiles& operator=(const StagedFiles&) = delete;
  ~StagedFiles();

  // The staging directory for targets in `target_dir`, created (with `target_dir` and its
  // parents, which are removed again when the set is not committed) on first use; stale
  // staging directories of dead processes there are removed.
  const std::string& staging_dir(const std::string& target_dir);
  // Writes `content` to the staged copy of `target` now; throws std::runtime_error naming
  // `target` and the reason (e.g. "No space left on device").
  void write(const std::string& target, const std::string& content);
  // Takes an existing file (written by another program, e.g. a plot) as the staged copy of
  // `target`: renamed into the staging directory (copied when on another file system).
  void adopt(const std::string& target, const std::string& file);
  // Moves the whole set into place (see above); returns the targets, in the order added.
  std::vector<std::string> commit();

 private:
  struct Entry {
    std::string target, staged;
  };
  std::string staged_path(const std::string& target);
  std::vector<std::pair<std::string, std::string>> dirs_;  // target dir, its staging dir
  std::vector<std::string> created_;  // directories made for the set, removed if it fails
  std::vector<Entry> entries_;
  bool committed_ = false;
};

// Removes `dir`'s staging directories left by processes of this host that no longer run
// (only names of the pattern above, owned by this user); returns how many.
int remove_stale_staging(const std::string& dir);

// Writes all (path, content) pairs as one set (see StagedFiles). Throws
// std::runtime_error, with nothing changed and no temporary left, when any write fails.
void write_files_atomically(const std::vector<std::pair<std::string, std::string>>& files);

// Writes only the files whose content differs from what is on disk; returns how many.
int update_files(const std::vector<std::pair<std::string, std::string>>& files);

}  // namespace ossicle
