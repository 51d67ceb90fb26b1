// MeasureImage's catch block is the one exception policy with scrubbing and bad_alloc on: what a
// core failure of each kind looks like to the client.
#include <gtest/gtest.h>

#include <filesystem>
#include <new>

#include "measure_test_support.h"

namespace anacal::server::testing {
namespace {

using ::testing::_;
using ::testing::Invoke;
namespace fs = std::filesystem;

std::string small_fits(const fs::path& dir) {
  io::Header h;
  h.set("PIXSCALE", 0.2);
  const fs::path p = dir / "small.fits";
  io::write_image(p.string(), core::ImageD(16, 16, 1.0), h);
  return read_bytes(p);
}

// Runs MeasureImage on an upload named my_field.fits with a core that calls `fail`; returns the
// status and, through `spool_path`, where the server kept the upload.
template <class Fail>
grpc::Status measure_failing(Fail&& fail, std::string* spool_path) {
  auto core = std::make_shared<MockCore>();
  TestServer ts(core);
  EXPECT_CALL(*core, measure(_)).WillOnce(Invoke([&](const pipeline::MeasureRequest& r) -> pipeline::MeasureOutcome {
    *spool_path = r.image_path;
    fail(r);
    return {};
  }));
  auto stub = ts.stub();
  v1::UploadImageResponse up;
  EXPECT_TRUE(upload(*stub, small_fits(ts.dir.path()), "my_field.fits", &up).ok());
  v1::MeasureImageRequest req;
  req.mutable_image()->set_upload_id(up.upload_id());
  return measure(*stub, req).status;
}

// Protects: a library exception naming the spool file reaches the client with the client's file
// name (before, only core errors were scrubbed).
TEST(MeasureHandlerExceptions, ALibraryExceptionIsInternalWithoutTheSpoolPath) {
  std::string spool_path;
  const grpc::Status st = measure_failing(
      [](const pipeline::MeasureRequest& r) {
        throw fs::filesystem_error("cannot map", r.image_path, std::make_error_code(std::errc::io_error));
      },
      &spool_path);
  ASSERT_FALSE(spool_path.empty());
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INTERNAL);
  EXPECT_EQ(st.error_message().find(spool_path), std::string::npos) << st.error_message();
  EXPECT_NE(st.error_message().find("my_field.fits"), std::string::npos) << st.error_message();
}

TEST(MeasureHandlerExceptions, OutOfMemoryIsResourceExhausted) {
  std::string spool_path;
  const grpc::Status st = measure_failing([](const pipeline::MeasureRequest&) { throw std::bad_alloc(); }, &spool_path);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(st.error_message(), "MeasureImage: out of memory");
}

// Protects: an exception of no standard type is INTERNAL from the handler (before, it left the
// handler and gRPC answered UNKNOWN "Unexpected error in RPC handling").
TEST(MeasureHandlerExceptions, AnExceptionOfUnknownTypeIsInternal) {
  std::string spool_path;
  const grpc::Status st = measure_failing([](const pipeline::MeasureRequest&) { throw 42; }, &spool_path);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INTERNAL);
  EXPECT_EQ(st.error_message(), "MeasureImage: an exception of unknown type");
}

}  // namespace
}  // namespace anacal::server::testing
