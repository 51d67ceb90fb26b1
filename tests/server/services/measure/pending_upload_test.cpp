// PendingUpload: UploadImage's clean-up on every exit path (the .part file and the spool bytes).
#include <gtest/gtest.h>

#include <fstream>
#include <stdexcept>

#include "measure_test_support.h"
#include "upload_spool.h"

namespace anacal::server::testing {
namespace {

namespace fs = std::filesystem;

const std::string kClient = "ipv4:127.0.0.1";
const std::string kId = "0123456789abcdef0123456789abcdef";

void write_bytes(const fs::path& p, std::size_t n) { std::ofstream(p, std::ios::binary) << std::string(n, 'x'); }

// Protects: an upload that ends in an exception of any type leaves no file and no held bytes.
TEST(PendingUpload, AnyExitBeforeCommitRemovesThePartFileAndGivesTheBytesBack) {
  TempDir dir;
  UploadSpool spool(dir.path(), 1 << 20, 3600);
  const auto receive_then_throw = [&](auto&& exception) {
    PendingUpload pending(spool, kClient, kId);
    pending.reserve(2880);
    write_bytes(pending.path(), 2880);
    EXPECT_EQ(spool.bytes_held(kClient), 2880);
    throw exception;
  };
  EXPECT_THROW(receive_then_throw(core::Error(core::ErrorCode::kDataLoss, "checksum")), core::Error);
  EXPECT_THROW(receive_then_throw(std::runtime_error("disk")), std::runtime_error);
  EXPECT_THROW(receive_then_throw(42), int);
  EXPECT_TRUE(dir.entries().size() == 1 && dir.entries()[0] == ".anacald-spool.lock") << dir.entries().size();
  EXPECT_EQ(spool.bytes_held(), 0);
  EXPECT_EQ(spool.bytes_held(kClient), 0);
}

TEST(PendingUpload, AFailedRenameGivesTheBytesBack) {
  TempDir dir;
  UploadSpool spool(dir.path(), 1 << 20, 3600);
  {
    PendingUpload pending(spool, kClient, kId);
    pending.reserve(2880);  // nothing received: the rename in commit() throws
    EXPECT_THROW(pending.commit("a.fits", 2880, std::string(64, '0')), std::filesystem::filesystem_error);
  }
  EXPECT_EQ(spool.bytes_held(), 0);
  EXPECT_EQ(spool.size(), 0u);
}

TEST(PendingUpload, CommitHandsFileAndBytesToTheSpoolEntry) {
  TempDir dir;
  UploadSpool spool(dir.path(), 1 << 20, 3600);
  {
    PendingUpload pending(spool, kClient, kId);
    pending.reserve(2880);
    write_bytes(pending.path(), 2880);
    const auto entry = pending.commit("a.fits", 2880, std::string(64, '0'));
    EXPECT_EQ(entry->path, dir.path() / (kId + ".fits"));
  }
  EXPECT_TRUE(fs::exists(dir.path() / (kId + ".fits")));  // kept after the guard went
  EXPECT_FALSE(fs::exists(dir.path() / ("." + kId + ".part")));
  EXPECT_EQ(spool.bytes_held(kClient), 2880);
  EXPECT_EQ(spool.find(kId)->file_name, "a.fits");
  EXPECT_TRUE(spool.remove(kId));
  EXPECT_EQ(spool.bytes_held(), 0);
}

}  // namespace
}  // namespace anacal::server::testing
