// A run folder's owner (RunLock) and the checkpoint writer's temporary file:
// one process writes a folder at a time, and two writers never share a
// temporary.
#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "../../support/process.hpp"
#include "core/checkpoint.hpp"
#include "core/errors.hpp"
#include "core/run_files.hpp"

using vmfer::test::slurp;
using vmfer::test::TempDir;
namespace fs = std::filesystem;
namespace vh = vmfer::host;

TEST_CASE("two checkpoint writers of one folder keep their own temporaries",
          "[host][checkpoint]") {
  // Both used checkpoint.vmfer.tmp: the second truncated the first's file,
  // and the second rename found nothing to rename.
  TempDir tmp;
  const std::string dir = tmp.path.string();
  const std::vector<uint8_t> a(1000, 1), b(3000, 2);
  vh::CheckpointWriter first(dir), second(dir);
  first.section("data", a);
  second.section("data", b);
  CHECK_NOTHROW(first.commit());
  CHECK(vh::CheckpointReader(dir + "/checkpoint.vmfer").read("data") == a);
  CHECK_NOTHROW(second.commit());
  CHECK(vh::CheckpointReader(dir + "/checkpoint.vmfer").read("data") == b);
  CHECK(std::distance(fs::directory_iterator(dir), fs::directory_iterator()) ==
        1);
}

TEST_CASE("a run folder has one owner at a time", "[host]") {
  TempDir tmp;
  const std::string dir = tmp.path.string();
  {
    const vh::RunLock lock(dir);
    CHECK(lock.stale_pid() == 0);
    CHECK(std::stol(slurp(dir + "/.lock")) == long(getpid()));
    // flock locks belong to an open file: a second one is refused even in
    // the same process, and in another.
    try {
      vh::RunLock again(dir);
      FAIL("a second lock was taken");
    } catch (const vh::RunError &e) {
      CHECK_THAT(e.what(), Catch::Contains("in use by process " +
                                           std::to_string(getpid())));
    }
    const pid_t child = fork();
    if (child == 0) {
      try {
        vh::RunLock other(dir);
        _exit(0);
      } catch (const vh::RunError &) {
        _exit(3);
      }
    }
    int status = 0;
    waitpid(child, &status, 0);
    CHECK(WEXITSTATUS(status) == 3);
  }
  CHECK_FALSE(fs::exists(dir + "/.lock"));
  CHECK_NOTHROW(vh::RunLock(dir));
}

TEST_CASE("a lock file of an ended process is taken over", "[host]") {
  TempDir tmp;
  const std::string dir = tmp.path.string();
  const pid_t dead = fork();
  if (dead == 0) _exit(0);
  waitpid(dead, nullptr, 0);
  std::ofstream(dir + "/.lock") << dead << "\n";
  const std::string leftover = dir + "/checkpoint.vmfer.tmp";
  std::ofstream(leftover) << "half a checkpoint";
  std::ofstream(dir + "/checkpoint.vmfer.tmp.1.0") << "another";
  const vh::RunLock lock(dir);
  CHECK(lock.stale_pid() == long(dead));
  CHECK(std::stol(slurp(dir + "/.lock")) == long(getpid()));
  CHECK_FALSE(fs::exists(leftover));
  CHECK_FALSE(fs::exists(dir + "/checkpoint.vmfer.tmp.1.0"));
}
