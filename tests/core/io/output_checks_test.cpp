// The checks made before any work on outputs derived from inputs (issue 12): an output naming an
// input (directly, through a symlink or a hard link) is refused instead of replacing the input;
// outputs of one run must be distinct files; a bad output directory or name is found up front;
// and a signal during a write removes the temporary file instead of leaving .OUT.tmp.PID.N.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "anacal/io/atomic_file.h"
#include "io_test_util.h"

namespace anacal::io {
namespace {

using core::ErrorCode;
using testing::expect_error;
using testing::read_bytes;
using testing::TempDir;
using testing::write_bytes;

TEST(CheckOutputNotInput, TheSameFileByNameSymlinkOrHardLinkIsRefusedNamingBoth) {
  TempDir dir;
  const std::string image = dir.file("image.fits"), psf = dir.file("psf.fits");
  write_bytes(image, "image bytes");
  write_bytes(psf, "psf bytes");
  std::filesystem::create_symlink(image, dir.file("link.fits"));
  std::filesystem::create_hard_link(psf, dir.file("hard.fits"));
  expect_error([&] { check_output_not_input(image, {image, psf}); }, ErrorCode::kInvalidArgument, {image, "input"});
  expect_error([&] { check_output_not_input(dir.file("./image.fits"), {psf, image}); }, ErrorCode::kInvalidArgument,
               {image});
  expect_error([&] { check_output_not_input(dir.file("link.fits"), {image}); }, ErrorCode::kInvalidArgument,
               {"link.fits", image});
  expect_error([&] { check_output_not_input(dir.file("hard.fits"), {image, psf}); }, ErrorCode::kInvalidArgument,
               {"hard.fits", psf});
  EXPECT_EQ(read_bytes(image), "image bytes");
}

TEST(CheckOutputNotInput, OtherFilesNewOutputsAndEmptyInputsPass) {
  TempDir dir;
  const std::string image = dir.file("image.fits"), old_output = dir.file("cat.fits");
  write_bytes(image, "image");
  write_bytes(old_output, "old catalogue");
  EXPECT_NO_THROW(check_output_not_input(old_output, {image, "", dir.file("missing.fits")}));
  EXPECT_NO_THROW(check_output_not_input(dir.file("new.fits"), {image}));
  EXPECT_NO_THROW(check_output_not_input("-", {image}));
}

TEST(CheckOutputsDistinct, TwoNamesOfOneFileExistingOrNotAreRefused) {
  TempDir dir;
  const std::string a = dir.file("a.fits");
  expect_error([&] { check_outputs_distinct({a, dir.file("b.fits"), dir.file("./a.fits")}); },
               ErrorCode::kInvalidArgument, {"a.fits", "same file"});
  write_bytes(a, "x");
  std::filesystem::create_symlink(a, dir.file("alias.fits"));
  expect_error([&] { check_outputs_distinct({a, dir.file("alias.fits")}); }, ErrorCode::kInvalidArgument,
               {"alias.fits"});
  EXPECT_NO_THROW(check_outputs_distinct({a, dir.file("b.fits"), "", "-"}));
}

TEST(CheckOutputPath, MissingDirectoryAndOverlongNamesAreFoundBeforeAnyWork) {
  TempDir dir;
  expect_error([&] { check_output_path(dir.file("no/such/dir/out.fits"), true); }, ErrorCode::kNotFound,
               {"does not exist"});
  expect_error([&] { check_output_path("", true); }, ErrorCode::kInvalidArgument, {"empty output path"});
  expect_error([&] { check_output_path(dir.file(std::string(300, 'n') + ".fits"), true); },
               ErrorCode::kInvalidArgument, {"bad output path"});
  std::string deep = dir.path().string();
  while (deep.size() < 5000) deep += "/" + std::string(200, 'd');
  expect_error([&] { check_output_path(deep + "/out.fits", true); }, ErrorCode::kInvalidArgument, {"bad output path"});
  write_bytes(dir.file("exists.fits"), "x");
  expect_error([&] { check_output_path(dir.file("exists.fits"), false); }, ErrorCode::kAlreadyExists, {"exists"});
  EXPECT_NO_THROW(check_output_path(dir.file("exists.fits"), true));
}

// A child writes an output's temporary file, then is killed with SIGTERM: the handler removes the
// temporary and the child still dies of the signal. (Before: a 0-byte .out.fits.tmp.PID.N stayed.)
TEST(AtomicOutputSignals, ATerminatedWriterLeavesNoTemporaryFile) {
  TempDir dir;
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    try {
      ::close(ready[0]);
      ::signal(SIGTERM, SIG_DFL);  // not inherited as ignored: the test needs the signal to arrive
      remove_temp_outputs_on_signals();
      AtomicOutput out(dir.file("out.fits"), false);
      write_bytes(out.temp_path(), "half a catalogue");
      const char byte = 1;
      (void)!::write(ready[1], &byte, 1);
      for (;;) ::pause();
    } catch (...) {
    }
    ::_exit(2);
  }
  ::close(ready[1]);
  char byte = 0;
  ASSERT_EQ(::read(ready[0], &byte, 1), 1);  // the temporary file exists now
  ::close(ready[0]);
  EXPECT_EQ(dir.entries().size(), 1u);
  ::kill(child, SIGTERM);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM) << status;
  EXPECT_TRUE(dir.entries().empty()) << dir.entries().front();
}

TEST(AtomicOutputSignals, CommittedAndDestroyedOutputsLeaveTheRegistry) {
  TempDir dir;
  for (int i = 0; i < 200; ++i) {  // more than the registry's slots: each is released
    AtomicOutput out(dir.file("out" + std::to_string(i % 3) + ".txt"), true);
    write_bytes(out.temp_path(), "x");
    if (i % 2) out.commit();
  }
  AtomicOutput live(dir.file("live.txt"), false);
  write_bytes(live.temp_path(), "x");
  const std::string committed = dir.file("out0.txt");
  remove_temp_outputs();  // what the signal handler does: only the live temporary goes
  EXPECT_FALSE(std::filesystem::exists(live.temp_path()));
  EXPECT_TRUE(std::filesystem::exists(committed));
}

}  // namespace
}  // namespace anacal::io
