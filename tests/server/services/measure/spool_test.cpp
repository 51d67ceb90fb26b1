// The upload spool's hardening (issue 12): TTL expiry on a timer, the start-up sweep of a killed
// daemon's files, one daemon per spool directory, and the per-client quota.
#include <gtest/gtest.h>

#include <thread>

#include "measure_test_support.h"
#include "upload_spool.h"

namespace anacal::server::testing {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

std::string tiny_fits_bytes(const fs::path& dir) {
  io::Header h;
  h.set("PIXSCALE", 0.2);
  const fs::path p = dir / "tiny-src.fits";
  io::write_image(p.string(), core::ImageD(16, 16, 1.0), h);
  const std::string bytes = read_bytes(p);
  fs::remove(p);
  return bytes;
}

void write_file(const fs::path& p, std::size_t bytes) { std::ofstream(p, std::ios::binary) << std::string(bytes, 'x'); }

// Waits (generously) for `done`; the expiry under test takes milliseconds.
template <typename F>
bool eventually(F&& done) {
  for (int i = 0; i < 1000; ++i) {
    if (done()) return true;
    std::this_thread::sleep_for(10ms);
  }
  return done();
}

const std::string kId = "0123456789abcdef0123456789abcdef";

// Protects: an upload nobody touches again goes at its TTL, not on the next spool call (before,
// expiry ran only inside reserve/find/DeleteUpload, so an idle server kept every upload).
TEST(UploadSpool, ExpiresOnATimerWithoutAnotherSpoolCall) {
  TempDir dir;
  UploadSpool spool(dir.path(), 1 << 20, /*ttl_s=*/0.05);
  const fs::path file = dir.path() / (kId + ".fits");
  write_file(file, 2880);
  spool.reserve("ipv4:127.0.0.1", 2880);
  spool.add("ipv4:127.0.0.1", kId, "a.fits", file, 2880, std::string(64, '0'));
  EXPECT_TRUE(eventually([&] { return spool.size() == 0; }));  // size() itself expires nothing
  EXPECT_FALSE(fs::exists(file));
  EXPECT_EQ(spool.bytes_held(), 0);
  EXPECT_EQ(spool.bytes_held("ipv4:127.0.0.1"), 0);
}

// Protects: an expiry thread waiting on an entry with a long TTL neither holds up destruction
// nor loses a later, shorter deadline.
TEST(UploadSpool, StopsPromptlyWithEntriesPending) {
  TempDir dir;
  auto spool = std::make_unique<UploadSpool>(dir.path(), 1 << 20, 3600);
  const fs::path file = dir.path() / (kId + ".fits");
  write_file(file, 10);
  spool->reserve("c", 10);
  spool->add("c", kId, "a.fits", file, 10, std::string(64, '0'));
  spool.reset();  // joins the expiry thread; the entry's file goes with the spool
  EXPECT_FALSE(fs::exists(file));
}

// Protects: a daemon killed mid-upload or mid-stream leaves `.<id>.part`, `<id>.fits`,
// `.<id>.fits|.ecsv` files and `simulate-<n>-<n>/` directories that nobody owns; the next start
// removes them (and only them).
TEST(UploadSpool, StartUpRemovesWhatAKilledDaemonLeft) {
  const std::string other = "fedcba9876543210fedcba9876543210";
  TestServer ts(std::make_shared<MockCore>(), [&](ServiceEnv& env) {
    write_file(env.spool_dir / ("." + kId + ".part"), 1000);
    write_file(env.spool_dir / (kId + ".fits"), 2880);
    write_file(env.spool_dir / ("." + other + ".ecsv"), 20);
    write_file(env.spool_dir / ("." + other + ".fits"), 30);
    write_file(env.spool_dir / "notes.txt", 5);       // not the spool's: left alone
    write_file(env.spool_dir / "field.fits", 5);      // not an upload id
    write_file(env.spool_dir / ".xyz.part", 5);       // not an upload id
    fs::create_directories(env.spool_dir / "simulate-123-4" / "sub");  // a simulation's output
    write_file(env.spool_dir / "simulate-123-4" / "image.fits", 2880);
    write_file(env.spool_dir / "simulate-123-4" / "sub" / "truth.csv", 10);
    fs::create_directories(env.spool_dir / "simulate-mine");  // not the service's name: left alone
  });
  std::vector<std::string> left;
  for (const auto& f : fs::directory_iterator(ts.env.spool_dir)) left.push_back(f.path().filename().string());
  std::sort(left.begin(), left.end());
  EXPECT_EQ(left, (std::vector<std::string>{".anacald-spool.lock", ".xyz.part", "field.fits", "notes.txt", "simulate-mine"}));
  EXPECT_EQ(ts.service->spool().bytes_held(), 0);
}

TEST(UploadSpool, SpoolFileNames) {
  EXPECT_TRUE(UploadSpool::is_spool_file_name(kId + ".fits"));
  EXPECT_TRUE(UploadSpool::is_spool_file_name("." + kId + ".part"));
  EXPECT_TRUE(UploadSpool::is_spool_file_name("." + kId + ".ecsv"));
  EXPECT_FALSE(UploadSpool::is_spool_file_name(kId + ".part"));
  EXPECT_FALSE(UploadSpool::is_spool_file_name("." + kId + ".txt"));
  EXPECT_FALSE(UploadSpool::is_spool_file_name("0123456789ABCDEF0123456789ABCDEF.fits"));
  EXPECT_FALSE(UploadSpool::is_spool_file_name(".anacald-spool.lock"));
  EXPECT_TRUE(UploadSpool::is_simulation_dir_name("simulate-3141592653-0"));
  EXPECT_FALSE(UploadSpool::is_simulation_dir_name("simulate-3141592653"));
  EXPECT_FALSE(UploadSpool::is_simulation_dir_name("simulate--1"));
  EXPECT_FALSE(UploadSpool::is_simulation_dir_name("simulate-1-x"));
}

// Protects: the start-up sweep must never remove the live uploads of another daemon that was
// (mis)configured with the same spool directory: the second one is refused instead.
TEST(UploadSpool, ASecondSpoolOnTheSameDirectoryIsRefused) {
  TempDir dir;
  UploadSpool first(dir.path(), 1 << 20, 60);
  try {
    UploadSpool second(dir.path(), 1 << 20, 60);
    ADD_FAILURE() << "a second spool on " << dir.path() << " was accepted";
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kFailedPrecondition);
    EXPECT_NE(std::string(e.what()).find("another anacald"), std::string::npos) << e.what();
  }
}

// Protects: one client can no longer fill the whole spool for everyone: beyond its quota it gets
// RESOURCE_EXHAUSTED naming max_spool_bytes_per_client while other clients still upload, and
// deleting or expiring its uploads gives its quota back.
TEST(UploadSpool, PerClientQuota) {
  TempDir dir;
  UploadSpool spool(dir.path(), 10000, 3600, 4000);
  spool.reserve("token:aaaa", 3000);
  try {
    spool.reserve("token:aaaa", 1500);
    ADD_FAILURE() << "over the client's quota";
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kResourceExhausted);
    EXPECT_NE(std::string(e.what()).find("max_spool_bytes_per_client 4000"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("token:aaaa"), std::string::npos) << e.what();
  }
  spool.reserve("token:bbbb", 4000);  // another client is not affected
  const fs::path file = dir.path() / (kId + ".fits");
  write_file(file, 3000);
  spool.add("token:aaaa", kId, "a.fits", file, 3000, std::string(64, '0'));
  EXPECT_EQ(spool.bytes_held("token:aaaa"), 3000);
  EXPECT_EQ(spool.bytes_held(), 7000);
  EXPECT_TRUE(spool.remove(kId));
  EXPECT_EQ(spool.bytes_held("token:aaaa"), 0);
  spool.reserve("token:aaaa", 4000);
  spool.unreserve("token:bbbb", 4000);
  spool.unreserve("token:aaaa", 4000);
  EXPECT_EQ(spool.bytes_held(), 0);
}

// The quota through UploadImage: all in-process calls come from one peer.
TEST(UploadSpool, UploadImageAnswersResourceExhaustedNamingTheQuota) {
  TestServer ts(std::make_shared<MockCore>(), [](ServiceEnv& env) {
    env.limits.max_upload_bytes = 20000;
    env.limits.max_spool_bytes = 100000;
    env.limits.max_spool_bytes_per_client = 12000;
  });
  auto stub = ts.stub();
  const std::string bytes = tiny_fits_bytes(ts.dir.path());  // 5760 bytes
  v1::UploadImageResponse first;
  ASSERT_TRUE(upload(*stub, bytes, "a.fits", &first).ok());
  ASSERT_TRUE(upload(*stub, bytes, "b.fits", nullptr).ok());
  const grpc::Status third = upload(*stub, bytes, "c.fits", nullptr);
  EXPECT_EQ(third.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(third.error_message().find("max_spool_bytes_per_client 12000"), std::string::npos) << third.error_message();
  grpc::ClientContext ctx;
  v1::DeleteUploadRequest del;
  del.set_upload_id(first.upload_id());
  v1::DeleteUploadResponse dr;
  ASSERT_TRUE(stub->DeleteUpload(&ctx, del, &dr).ok());
  EXPECT_TRUE(upload(*stub, bytes, "c.fits", nullptr).ok());  // the quota is back
  EXPECT_EQ(ts.service->spool().bytes_held(), 2 * static_cast<std::int64_t>(bytes.size()));
}

// Protects: a client that dies mid-upload (the stream is cancelled) leaves no `.part` file and
// gives its reserved bytes back at once, not at the TTL.
TEST(UploadSpool, ACancelledUploadLeavesNothing) {
  TestServer ts(std::make_shared<MockCore>(), [](ServiceEnv& env) { env.limits.chunk_bytes = 4096; });
  auto stub = ts.stub();
  grpc::ClientContext ctx;
  v1::UploadImageResponse r;
  auto writer = stub->UploadImage(&ctx, &r);
  v1::UploadImageRequest msg;
  msg.mutable_header()->set_file_name("big.fits");
  msg.mutable_header()->set_total_bytes(2880 * 100);
  msg.mutable_header()->set_sha256(std::string(64, 'a'));
  ASSERT_TRUE(writer->Write(msg));
  v1::UploadImageRequest chunk;
  chunk.set_chunk(std::string("SIMPLE  =                    T") + std::string(2850, ' '));
  ASSERT_TRUE(writer->Write(chunk));
  EXPECT_TRUE(eventually([&] { return ts.service->spool().bytes_held() == 2880 * 100; }));
  ctx.TryCancel();
  EXPECT_EQ(writer->Finish().error_code(), grpc::StatusCode::CANCELLED);
  EXPECT_TRUE(eventually([&] { return ts.service->spool().bytes_held() == 0; }));
  EXPECT_TRUE(eventually([&] {
    for (const auto& f : fs::directory_iterator(ts.env.spool_dir))
      if (f.path().extension() == ".part") return false;
    return true;
  }));
}

}  // namespace
}  // namespace anacal::server::testing
