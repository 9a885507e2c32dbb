// tools/output_folder.hpp: temporaries renamed into place only by commit(), removed otherwise;
// the folder's lock; a folder where nothing can be created refused before any work.

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>
#include <vector>

#include "tools/csv.hpp"
#include "tools/output_folder.hpp"

namespace fs = std::filesystem;
using rins::tools::InputError;
using rins::tools::OutputFolder;

namespace {

fs::path fresh(const std::string& name) {
  const fs::path dir = fs::path(RINS_BINARY_DIR) / "test_output_folder" / name;
  fs::remove_all(dir);
  return dir;
}

void put(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

std::string get(const fs::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), {}};
}

/// The names in `dir` other than the lock file.
std::vector<std::string> files(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename() != rins::tools::kLockFile) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

TEST(OutputFolder, CommitRenamesTheTemporariesIntoPlace) {
  const fs::path dir = fresh("commit");
  OutputFolder out(dir / "sub", "test");  // created with its parents
  const fs::path t = out.temp("a.csv");
  EXPECT_EQ(t, dir / "sub" / (".a.csv.tmp." + std::to_string(::getpid())));
  EXPECT_EQ(out.temp("a.csv"), t);
  put(t, "new");
  EXPECT_FALSE(fs::exists(out.final_path("a.csv")));
  out.commit();
  EXPECT_EQ(get(dir / "sub" / "a.csv"), "new");
  EXPECT_EQ(files(dir / "sub"), std::vector<std::string>{"a.csv"});
}

TEST(OutputFolder, WithoutCommitTheEarlierResultStands) {
  const fs::path dir = fresh("no_commit");
  fs::create_directories(dir);
  put(dir / "a.csv", "earlier");
  {
    OutputFolder out(dir, "test");
    put(out.temp("a.csv"), "partial");
    put(out.temp("b.csv"), "partial");
  }  // a failure: no commit
  EXPECT_EQ(get(dir / "a.csv"), "earlier");
  EXPECT_EQ(files(dir), std::vector<std::string>{"a.csv"});
}

TEST(OutputFolder, DropRemovesTheTemporaryAndTheEarlierFile) {
  const fs::path dir = fresh("drop");
  fs::create_directories(dir);
  put(dir / "smoothed.yaml", "earlier");
  OutputFolder out(dir, "test");
  put(out.temp("a.csv"), "new");
  put(out.temp("smoothed.yaml"), "partial");
  out.drop("smoothed.yaml");
  out.commit();
  EXPECT_EQ(files(dir), std::vector<std::string>{"a.csv"});
}

TEST(OutputFolder, ASecondHolderIsRefusedNamingTheFirst) {
  const fs::path dir = fresh("lock");
  std::optional<OutputFolder> first(std::in_place, dir, "calibrate");
  EXPECT_EQ(get(dir / rins::tools::kLockFile), "rins calibrate (pid " + std::to_string(::getpid()) + ")\n");
  try {
    OutputFolder second(dir, "smooth");
    FAIL() << "the second holder was not refused";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), dir.string() + " is in use by rins calibrate (pid " + std::to_string(::getpid()) +
                                         "); wait for it to finish or give another --out");
  }
  first.reset();
  EXPECT_NO_THROW(OutputFolder(dir, "smooth"));  // released
}

TEST(OutputFolder, TemporariesOfAKilledRunAreRemoved) {
  const fs::path dir = fresh("stale");
  fs::create_directories(dir);
  put(dir / ".states.csv.tmp.99999999", "killed");
  put(dir / ".keep.tmp.x", "not a temporary");
  OutputFolder out(dir, "test");
  EXPECT_EQ(files(dir), std::vector<std::string>{".keep.tmp.x"});
}

TEST(OutputFolder, NotADirectoryIsBadInput) {
  const fs::path dir = fresh("not_a_directory");
  fs::create_directories(dir);
  put(dir / "file", "x");
  EXPECT_THROW(OutputFolder(dir / "file", "test"), InputError);
  EXPECT_THROW(OutputFolder(dir / "file" / "sub", "test"), InputError);
}

TEST(OutputFolder, NotWritableIsBadInput) {
  const fs::path dir = fresh("not_writable");
  const fs::path ro = dir / "ro";
  fs::create_directories(ro);
  ::chmod(ro.c_str(), 0555);
  if (::access(ro.c_str(), W_OK) == 0) {  // root: permission bits do not stop it (see check_readonly.sh)
    ::chmod(ro.c_str(), 0755);
    GTEST_SKIP() << "permission bits do not stop this user";
  }
  try {
    OutputFolder out(ro, "test");
    FAIL() << "a read-only folder was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("output directory " + ro.string() + " is not writable"), std::string::npos);
  }
  ::chmod(ro.c_str(), 0755);
}
