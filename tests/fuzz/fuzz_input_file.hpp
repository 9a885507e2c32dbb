#pragma once
// The readers of tools/log_io.hpp take a path: a fuzz input is handed to them as an in-memory file
// (memfd_create), reopened by its /proc/self/fd path, so every run reads from the start of a fresh
// open file and nothing touches the disk. One file per process, rewritten for every input.

#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace rins::fuzz {

/// Replaces the contents of the process's in-memory file by `data` and returns its path.
/// Aborts (a failure of the harness, not a finding) if the file cannot be made or written.
inline const std::string& input_file(const std::uint8_t* data, std::size_t size) {
  static const int fd = memfd_create("rins_fuzz_input", 0);
  static const std::string path = "/proc/self/fd/" + std::to_string(fd);
  if (fd < 0 || ftruncate(fd, 0) != 0) {
    std::perror("rins fuzz: memfd");
    std::abort();
  }
  for (std::size_t done = 0; done < size;) {
    const ssize_t n = pwrite(fd, data + done, size - done, static_cast<off_t>(done));
    if (n <= 0) {
      std::perror("rins fuzz: pwrite");
      std::abort();
    }
    done += static_cast<std::size_t>(n);
  }
  return path;
}

}  // namespace rins::fuzz
