// MeasurementService on 127.0.0.1:0 with the real core (pipeline::measure_image) on a small crop
// of the reference field: stream order, columns identical to measure_image's table, cancel,
// deadline, oversize messages, upload failures and path checks, the server serving throughout.
#include <gtest/gtest.h>

#include <cstring>

#include <thread>

#include "anacal/config/config_builder.h"
#include "anacal/io/table.h"
#include "measure_test_support.h"

namespace anacal::server::testing {
namespace {

// Columns compared bit for bit: "identical" includes the NaN of ra/dec without a WCS (NaN != NaN).
bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

namespace fs = std::filesystem;

// A 192x192 crop of the reference field (keeps PIXSCALE and NOISEVAR).
fs::path tiny_field(const fs::path& dir, int size = 192, const std::string& name = "field.fits") {
  const std::string ref = std::string(ANACAL_REFERENCE_DIR) + "/fpfs/isolated_exp/image.fits";
  const io::FitsImage full = io::read_image(ref);
  core::ImageD crop(size, size);
  const int offset = size <= 900 ? 100 : 0;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) crop(y, x) = full.pixels(y + offset, x + offset);
  const fs::path p = dir / name;
  io::write_image(p.string(), crop, full.header);
  return p;
}

v1::MeasureImageRequest request_for(const std::string& path) {
  v1::MeasureImageRequest req;
  req.set_request_id("loop");
  req.mutable_image()->set_server_path(path);
  req.set_renoise(v1::RENOISE_MODE_NONE);
  req.mutable_estimator()->add_overrides("bound=20");
  return req;
}

pipeline::MeasureRequest local_request(const std::string& path) {
  pipeline::MeasureRequest r;
  r.image_path = path;
  r.renoise = pipeline::RenoiseMode::kNone;
  config::ConfigBuilder b;
  b.add_override("bound=20");
  r.settings = b.build();
  r.threads = 1;
  return r;
}

class Loopback : public ::testing::Test {
 protected:
  void SetUp() override {
    server_ = std::make_unique<TestServer>(real_measurement_core(), [](ServiceEnv& env) {
      env.limits.max_message_bytes = 1 << 20;
      env.limits.chunk_bytes = 256 << 10;
    }, /*tcp=*/true);
    ASSERT_GT(server_->port, 0);
    field_ = tiny_field(server_->root());
  }
  std::unique_ptr<TestServer> server_;
  fs::path field_;
};

TEST_F(Loopback, ColumnsAreIdenticalToMeasureImage) {
  const pipeline::MeasureOutcome local = pipeline::measure_image(local_request(field_.string()));
  ASSERT_GT(local.catalogue.num_rows(), 0u);
  for (bool raw : {false, true}) {
    auto req = request_for(field_.string());
    req.set_threads(1);
    req.mutable_output()->set_raw_columns(raw);
    req.mutable_output()->set_batch_bytes(4096);  // several batches even for a small catalogue
    const Events ev = measure(*server_->stub(), req);
    ASSERT_TRUE(ev.status.ok()) << ev.status.error_message();
    // schema -> batches -> summary, with only progress/log before the schema.
    int stage = 0;  // 0 before schema, 1 batches, 2 summary seen
    for (const auto& e : ev.all) {
      if (e.has_schema()) {
        EXPECT_EQ(stage, 0);
        stage = 1;
      } else if (e.has_batch()) {
        EXPECT_EQ(stage, 1);
      } else if (e.has_summary()) {
        EXPECT_EQ(stage, 1);
        stage = 2;
      } else {
        EXPECT_TRUE(e.has_progress() || e.has_log());
      }
    }
    EXPECT_EQ(stage, 2);
    EXPECT_TRUE(ev.all.back().has_summary());
    const auto& schema = *ev.schema();
    ASSERT_EQ(static_cast<std::size_t>(schema.columns_size()), local.catalogue.columns().size());
    EXPECT_EQ(schema.total_rows(), static_cast<std::int64_t>(local.catalogue.num_rows()));
    for (int c = 0; c < schema.columns_size(); ++c) {
      const io::Column& col = local.catalogue.columns()[c];
      EXPECT_EQ(schema.columns(c).name(), col.name);
      EXPECT_EQ(schema.columns(c).unit(), col.unit);
      if (schema.columns(c).dtype() != v1::DATA_TYPE_FLOAT64) continue;
      std::vector<double> got;
      for (const auto& e : ev.all) {
        if (!e.has_batch()) continue;
        const auto& column = e.batch().columns(c);
        if (raw) {
          const std::size_t at = got.size();
          got.resize(at + column.raw_le().size() / 8);
          std::memcpy(got.data() + at, column.raw_le().data(), column.raw_le().size());
        } else {
          got.insert(got.end(), column.f8().values().begin(), column.f8().values().end());
        }
      }
      EXPECT_TRUE(same_bits(got, std::get<std::vector<double>>(col.data))) << col.name;
    }
    const auto& s = *ev.summary();
    EXPECT_EQ(s.detections(), static_cast<std::int64_t>(local.process.detections));
    EXPECT_EQ(s.g1(), local.shear.g1);
    EXPECT_EQ(s.nx(), 192);
    std::string confsha;
    for (const auto& card : schema.header())
      if (card.key() == "CONFSHA") confsha = card.value();
    EXPECT_EQ(confsha, *local.catalogue.header().get_string("CONFSHA"));
  }
}

TEST_F(Loopback, UploadedImageMeasuresLikeTheServerPath) {
  auto stub = server_->stub();
  v1::UploadImageResponse up;
  const std::string bytes = read_bytes(field_);
  ASSERT_TRUE(upload(*stub, bytes, "field.fits", &up, {}, -1, 256 << 10).ok());
  auto by_upload = request_for("");
  by_upload.mutable_image()->set_upload_id(up.upload_id());
  by_upload.mutable_output()->set_format(v1::OUTPUT_FORMAT_FITS);
  auto by_path = request_for(field_.string());
  by_path.mutable_output()->set_format(v1::OUTPUT_FORMAT_FITS);
  const Events a = measure(*stub, by_upload), b = measure(*stub, by_path);
  ASSERT_TRUE(a.status.ok()) << a.status.error_message();
  ASSERT_TRUE(b.status.ok()) << b.status.error_message();
  auto file_of = [&](const Events& ev, const char* name) {
    std::string data;
    for (const auto& e : ev.all)
      if (e.has_file()) data += e.file().data();
    const fs::path p = server_->dir.path() / name;
    std::ofstream(p, std::ios::binary) << data;
    return io::read_fits_table(p.string());
  };
  const io::Table ta = file_of(a, "a.fits"), tb = file_of(b, "b.fits");
  ASSERT_EQ(ta.columns().size(), tb.columns().size());
  for (const auto& c : ta.columns()) EXPECT_TRUE(same_bits(ta.as_double(c.name), tb.as_double(c.name))) << c.name;
  EXPECT_EQ(ta.header().get_string("IMAGE"), std::optional<std::string>("field.fits"));
  EXPECT_EQ(ta.header().get_string("IMAGESHA"), tb.header().get_string("IMAGESHA"));
}

TEST_F(Loopback, CancelMidStreamAndDeadlineLeaveTheServerServing) {
  // A bigger field so the measurement is still running when the cancel arrives.
  const fs::path big = tiny_field(server_->root(), 1000, "big.fits");
  auto stub = server_->stub();
  {
    grpc::ClientContext ctx;
    auto req = request_for(big.string());
    req.set_threads(1);
    auto reader = stub->MeasureImage(&ctx, req);
    v1::MeasureEvent e;
    ASSERT_TRUE(reader->Read(&e));
    ctx.TryCancel();
    while (reader->Read(&e)) {
    }
    EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::CANCELLED);
  }
  const Events late = measure(*stub, request_for(big.string()), std::chrono::milliseconds(50));
  EXPECT_EQ(late.status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  EXPECT_TRUE(measure(*stub, request_for(field_.string())).status.ok());
}

TEST_F(Loopback, OversizeMessageIsResourceExhausted) {
  auto req = request_for(field_.string());
  req.mutable_estimator()->add_yaml(std::string(2 << 20, '#'));  // 2 MiB > the 1 MiB limit
  const Events ev = measure(*server_->stub(), req);
  EXPECT_EQ(ev.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_TRUE(measure(*server_->stub(), request_for(field_.string())).status.ok());
}

TEST_F(Loopback, BadUploadsPathsAndLimits) {
  auto stub = server_->stub();
  const std::string bytes = read_bytes(field_);
  EXPECT_EQ(upload(*stub, bytes.substr(0, bytes.size() - 2880), "f.fits", nullptr, core::sha256_hex(bytes),
                   static_cast<std::int64_t>(bytes.size()), 256 << 10)
                .error_code(),
            grpc::StatusCode::DATA_LOSS);  // truncated
  EXPECT_EQ(upload(*stub, std::string(8640, 'x'), "f.txt", nullptr, {}, -1).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(upload(*stub, bytes, "f.fits", nullptr, core::sha256_hex("other"), -1, 256 << 10).error_code(),
            grpc::StatusCode::DATA_LOSS);
  // A FITS file whose data is cut off but whose upload checks out is corrupt FITS for the core.
  const std::string cut = bytes.substr(0, 2880 * 3);
  v1::UploadImageResponse up;
  ASSERT_TRUE(upload(*stub, cut, "cut.fits", &up).ok());
  auto req = request_for("");
  req.mutable_image()->set_upload_id(up.upload_id());
  const Events corrupt = measure(*stub, req);
  EXPECT_TRUE(corrupt.status.error_code() == grpc::StatusCode::DATA_LOSS ||
              corrupt.status.error_code() == grpc::StatusCode::INVALID_ARGUMENT)
      << corrupt.status.error_code() << " " << corrupt.status.error_message();
  EXPECT_EQ(corrupt.status.error_message().find(server_->env.spool_dir.string()), std::string::npos);

  const fs::path outside = server_->outside() / "field.fits";
  fs::copy_file(field_, outside);
  EXPECT_EQ(measure(*stub, request_for(outside.string())).status.error_code(), grpc::StatusCode::PERMISSION_DENIED);
  req.mutable_image()->set_upload_id("0123");
  EXPECT_EQ(measure(*stub, req).status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_TRUE(measure(*stub, request_for(field_.string())).status.ok());
}

TEST(LoopbackLimits, MaxPixelsIsCheckedBeforeReading) {
  TestServer ts(real_measurement_core(), [](ServiceEnv& env) { env.limits.max_pixels = 100; }, true);
  const fs::path f = tiny_field(ts.root(), 32);
  const Events ev = measure(*ts.stub(), request_for(f.string()));
  EXPECT_EQ(ev.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(ev.status.error_message().find("100"), std::string::npos);
}

}  // namespace
}  // namespace anacal::server::testing
