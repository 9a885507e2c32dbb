#include "tools/output_folder.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <system_error>

#include "tools/csv.hpp"

namespace rins::tools {
namespace fs = std::filesystem;
namespace {

std::string errno_text() { return std::strerror(errno); }

/// `.<name>.tmp.<digits>`: a temporary of some run.
bool is_temporary(const std::string& file) {
  if (file.size() < 2 || file[0] != '.') return false;
  const auto at = file.rfind(".tmp.");
  if (at == std::string::npos || at == 0) return false;
  const std::string pid = file.substr(at + 5);
  return !pid.empty() && std::all_of(pid.begin(), pid.end(), [](char c) { return c >= '0' && c <= '9'; });
}

/// The holder's line in the lock file (empty if it cannot be read).
std::string read_holder(int fd) {
  char buf[256];
  const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
  if (n <= 0) return {};
  std::string s(buf, static_cast<std::size_t>(n));
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  return s;
}

}  // namespace

fs::path prepare_output_dir(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw InputError("cannot create output directory " + dir.string() + ": " +
                     (ec ? ec.message() : std::string("a file of that name exists")));
  return dir;
}

OutputFolder::OutputFolder(fs::path dir, const std::string& command) : dir_(std::move(dir)) {
  prepare_output_dir(dir_);
  const std::string pid = std::to_string(::getpid());
  {  // writable: create and remove a probe file, before any work
    const fs::path probe = dir_ / (".rins.probe." + pid);
    const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd < 0) throw InputError("output directory " + dir_.string() + " is not writable: " + errno_text());
    ::close(fd);
    ::unlink(probe.c_str());
  }
  const fs::path lock = dir_ / kLockFile;
  lock_fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock_fd_ < 0) throw InputError("output directory " + dir_.string() + ": cannot open " + lock.string() + ": " + errno_text());
  if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    const std::string holder = read_holder(lock_fd_);
    ::close(lock_fd_);
    lock_fd_ = -1;
    if (err == EWOULDBLOCK)
      throw InputError(dir_.string() + " is in use by " + (holder.empty() ? std::string("another rins run") : holder) +
                       "; wait for it to finish or give another --out");
    throw InputError("output directory " + dir_.string() + ": cannot lock " + lock.string() + ": " + std::strerror(err));
  }
  const std::string holder = "rins " + command + " (pid " + pid + ")\n";
  if (::ftruncate(lock_fd_, 0) != 0 || ::pwrite(lock_fd_, holder.data(), holder.size(), 0) < 0) {
    // the lock holds all the same; only the message of a second run would lack the holder
  }
  // with the lock held, temporaries in the folder are those of a run that was killed
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(dir_, ec))
    if (is_temporary(e.path().filename().string())) fs::remove(e.path(), ec);
}

OutputFolder::~OutputFolder() {
  if (!committed_)
    for (const Entry& e : files_) ::unlink(e.temp.c_str());
  if (lock_fd_ >= 0) {
    if (::ftruncate(lock_fd_, 0) != 0) {
      // an outdated holder line is harmless: the flock is the lock
    }
    ::close(lock_fd_);
  }
}

fs::path OutputFolder::temp(const std::string& name) {
  if (committed_) throw std::logic_error(dir_.string() + ": " + name + " asked for after commit");
  for (const Entry& e : files_)
    if (e.name == name) return e.temp;
  files_.push_back({name, dir_ / ("." + name + ".tmp." + std::to_string(::getpid()))});
  return files_.back().temp;
}

void OutputFolder::drop(const std::string& name) {
  const auto it = std::find_if(files_.begin(), files_.end(), [&](const Entry& e) { return e.name == name; });
  if (it != files_.end()) {
    ::unlink(it->temp.c_str());
    files_.erase(it);
  }
  dropped_.push_back(name);
}

void OutputFolder::commit() {
  if (committed_) return;
  for (const Entry& e : files_) {
    const fs::path target = final_path(e.name);
    if (::rename(e.temp.c_str(), target.c_str()) != 0)
      throw std::runtime_error("cannot move " + e.temp.string() + " to " + target.string() + ": " + errno_text());
  }
  committed_ = true;
  for (const std::string& name : dropped_)
    if (std::none_of(files_.begin(), files_.end(), [&](const Entry& e) { return e.name == name; })) {
      std::error_code ec;
      fs::remove(final_path(name), ec);
    }
}

}  // namespace rins::tools
