#pragma once
// The output folder of one run of a `rins` command: exclusive, checked before the work, and
// atomic. Every output file is written to a temporary file beside its final name
// (`DIR/.<name>.tmp.<pid>`) and renamed into place by commit(), only when the whole run has
// succeeded; a run that fails (an exception, so no commit) removes its temporaries and leaves
// an earlier result in the folder untouched.

#include <filesystem>
#include <string>
#include <vector>

namespace rins::tools {

/// The lock file of an output folder (flock; it holds the pid and the command of the holder).
inline constexpr const char* kLockFile = ".rins.lock";

/// Creates `dir` (and parents) if needed. Throws InputError if it cannot be a directory.
std::filesystem::path prepare_output_dir(const std::filesystem::path& dir);

class OutputFolder {
 public:
  /// Creates `dir` (and parents) if needed, checks that a file can be created in it (a probe
  /// file, created and removed) and takes the folder's lock (flock LOCK_EX|LOCK_NB on
  /// DIR/.rins.lock, which then reads `rins <command> (pid N)`). Temporaries that a killed run
  /// left behind (`.<name>.tmp.<pid>`) are removed. Throws InputError (exit 2): not a
  /// directory, not writable, or in use by another run.
  OutputFolder(std::filesystem::path dir, const std::string& command);
  /// Removes the temporaries not committed and releases the lock.
  ~OutputFolder();
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;

  const std::filesystem::path& dir() const { return dir_; }
  /// Registers `name` (a file name in the folder) as an output of this run and returns the
  /// temporary path to write it to (the same path when asked again).
  std::filesystem::path temp(const std::string& name);
  /// DIR/name: where the file is once committed (the path to report).
  std::filesystem::path final_path(const std::string& name) const { return dir_ / name; }
  /// `name` is not produced by this run after all: its temporary, if any, is removed, and a file
  /// of that name from an earlier run is removed at commit, so that the folder holds one run's
  /// files only.
  void drop(const std::string& name);
  /// Renames every temporary into place (in the order they were registered) and removes the
  /// dropped names. Throws std::runtime_error if a rename fails.
  void commit();

 private:
  struct Entry {
    std::string name;
    std::filesystem::path temp;
  };
  std::filesystem::path dir_;
  std::vector<Entry> files_;
  std::vector<std::string> dropped_;
  int lock_fd_ = -1;
  bool committed_ = false;
};

}  // namespace rins::tools
