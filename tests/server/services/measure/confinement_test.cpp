// MeasureImage hardening (issue 12): every path a request names goes through the path policy,
// settings included; the output never replaces an input; the admission slot is free while the
// catalogue streams; a client that stops reading is cancelled.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "measure_test_support.h"

namespace anacal::server::testing {
namespace {

using ::testing::_;
using ::testing::Invoke;
namespace fs = std::filesystem;

pipeline::MeasureOutcome rows_outcome(std::size_t rows) {
  pipeline::MeasureOutcome out;
  std::vector<double> x(rows), y(rows);
  for (std::size_t i = 0; i < rows; ++i) x[i] = y[i] = static_cast<double>(i);
  out.catalogue.add("x", x);
  out.catalogue.add("y", y);
  out.process.detections = rows;
  return out;
}

v1::MeasureImageRequest request_for(const fs::path& image) {
  v1::MeasureImageRequest req;
  req.set_request_id("c1");
  req.mutable_image()->set_server_path(image.string());
  req.set_renoise(v1::RENOISE_MODE_NONE);
  return req;
}

// A PSF file named in the estimator settings (override or YAML) was opened by the server without
// any check, even with no allowed root, and answered as an oracle of what exists.
TEST(MeasureConfinement, PsfFileInSettingsIsConfinedLikeEveryServerPath) {
  auto core = std::make_shared<MockCore>();
  TestServer ts(core);
  EXPECT_CALL(*core, measure(_)).Times(0);
  auto stub = ts.stub();
  const fs::path img = ts.root() / "img.fits";
  std::ofstream(img) << "x";
  const fs::path outside_psf = ts.outside() / "psf.fits";
  std::ofstream(outside_psf) << "x";

  auto with_override = request_for(img);
  with_override.mutable_estimator()->add_overrides("observation.psf.model=image");
  with_override.mutable_estimator()->add_overrides("observation.psf.file=" + outside_psf.string());
  Events ev = measure(*stub, with_override);
  EXPECT_EQ(ev.status.error_code(), grpc::StatusCode::PERMISSION_DENIED) << ev.status.error_message();
  EXPECT_NE(ev.status.error_message().find("observation.psf.file"), std::string::npos) << ev.status.error_message();

  auto with_yaml = request_for(img);
  with_yaml.mutable_estimator()->add_yaml("observation:\n  psf:\n    model: image\n    file: " + outside_psf.string() + "\n");
  EXPECT_EQ(measure(*stub, with_yaml).status.error_code(), grpc::StatusCode::PERMISSION_DENIED);

  // No oracle: a missing file, a directory and /etc/shadow outside the roots answer alike.
  for (const std::string p : {(ts.outside() / "missing.fits").string(), ts.outside().string(), std::string("/etc/shadow"),
                              (ts.root() / ".." / "outside" / "psf.fits").string()}) {
    auto r = request_for(img);
    r.mutable_estimator()->add_overrides("observation.psf.model=image");
    r.mutable_estimator()->add_overrides("observation.psf.file='" + p + "'");
    const Events e = measure(*stub, r);
    EXPECT_EQ(e.status.error_code(), grpc::StatusCode::PERMISSION_DENIED) << p << ": " << e.status.error_message();
  }
  // A relative name is refused too (it would resolve against the daemon's working directory).
  auto relative = request_for(img);
  relative.mutable_estimator()->add_overrides("observation.psf.model=image");
  relative.mutable_estimator()->add_overrides("observation.psf.file=psf.fits");
  EXPECT_EQ(measure(*stub, relative).status.error_code(), grpc::StatusCode::PERMISSION_DENIED);
}

TEST(MeasureConfinement, PsfFileInSettingsWithNoAllowedRootIsRefused) {
  auto core = std::make_shared<MockCore>();
  TestServer ts(core, [](ServiceEnv& env) { env.paths = PathPolicy(); });
  EXPECT_CALL(*core, measure(_)).Times(0);
  auto stub = ts.stub();
  const fs::path local = ts.dir.path() / "img.fits";
  io::write_image(local.string(), core::ImageD(16, 16, 1.0), io::Header());
  v1::UploadImageResponse up;
  ASSERT_TRUE(upload(*stub, read_bytes(local), "img.fits", &up).ok());
  const fs::path psf = ts.outside() / "psf.fits";
  std::ofstream(psf) << "x";
  v1::MeasureImageRequest req;
  req.mutable_image()->set_upload_id(up.upload_id());
  req.mutable_estimator()->add_overrides("observation.psf.model=image");
  req.mutable_estimator()->add_overrides("observation.psf.file=" + psf.string());
  const Events ev = measure(*stub, req);
  EXPECT_EQ(ev.status.error_code(), grpc::StatusCode::PERMISSION_DENIED) << ev.status.error_message();
}

// A PSF file under the root, named in the settings, reaches the core as its canonical path, and a
// name with a quote or a newline arrives intact (settings are typed, never re-quoted text).
TEST(MeasureConfinement, PsfPathsWithQuotesAndNewlinesReachTheCoreIntact) {
  auto core = std::make_shared<MockCore>();
  TestServer ts(core);
  const fs::path img = ts.root() / "img.fits";
  std::ofstream(img) << "x";
  const fs::path odd = ts.root() / "it's a\npsf.fits";
  std::ofstream(odd) << "x";
  std::vector<std::string> seen;
  EXPECT_CALL(*core, measure(_)).WillRepeatedly(Invoke([&](const pipeline::MeasureRequest& r) {
    seen.push_back(r.settings.observation.psf.file);
    return rows_outcome(1);
  }));
  auto typed = request_for(img);
  typed.mutable_psf()->set_model(v1::PSF_MODEL_IMAGE);
  typed.mutable_psf()->mutable_image()->set_server_path(odd.string());
  ASSERT_TRUE(measure(*ts.stub(), typed).status.ok());
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(seen[0], fs::canonical(odd).string());
}

// `output.server_output_path` naming the input image (or the PSF, by a hard link) with overwrite
// replaced the input with the catalogue.
TEST(MeasureConfinement, ServerOutputNamingAnInputIsRefusedAndTheInputKept) {
  auto core = std::make_shared<MockCore>();
  TestServer ts(core);
  EXPECT_CALL(*core, measure(_)).Times(0);
  const fs::path img = ts.root() / "img.fits";
  std::ofstream(img) << "image bytes";
  const fs::path psf = ts.root() / "psf.fits";
  std::ofstream(psf) << "psf bytes";
  fs::create_hard_link(psf, ts.root() / "psf_link.fits");
  auto req = request_for(img);
  req.mutable_output()->set_server_output_path(img.string());
  req.mutable_output()->set_overwrite(true);
  Events ev = measure(*ts.stub(), req);
  EXPECT_EQ(ev.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << ev.status.error_message();
  EXPECT_EQ(read_bytes(img), "image bytes");

  req.mutable_psf()->set_model(v1::PSF_MODEL_IMAGE);
  req.mutable_psf()->mutable_image()->set_server_path(psf.string());
  req.mutable_output()->set_server_output_path((ts.root() / "psf_link.fits").string());
  ev = measure(*ts.stub(), req);
  EXPECT_EQ(ev.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << ev.status.error_message();
  EXPECT_EQ(read_bytes(psf), "psf bytes");
}

// A worker slot stayed held while the catalogue streamed: with one slot and no queue, a client
// that stopped reading made every other request RESOURCE_EXHAUSTED.
TEST(MeasureStreaming, TheSlotIsFreeWhileTheCatalogueStreams) {
  auto core = std::make_shared<MockCore>();
  TestServer ts(
      core, [](ServiceEnv& env) { env.admission = std::make_shared<Admission>(1, 0, 1); }, /*tcp=*/true);
  const fs::path img = ts.root() / "img.fits";
  std::ofstream(img) << "x";
  std::atomic<int> calls{0};
  EXPECT_CALL(*core, measure(_)).WillRepeatedly(Invoke([&](const pipeline::MeasureRequest&) {
    // The first catalogue is far larger than the transport's buffers, so its stream blocks.
    return rows_outcome(++calls == 1 ? 2'000'000 : 3);
  }));
  auto stub = ts.stub();
  grpc::ClientContext slow;
  auto reader = stub->MeasureImage(&slow, request_for(img));
  v1::MeasureEvent e;
  bool schema = false;
  while (!schema && reader->Read(&e)) schema = e.has_schema();
  ASSERT_TRUE(schema);  // the core has run; the client now stops reading
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const Events other = measure(*stub, request_for(img));
  EXPECT_TRUE(other.status.ok()) << other.status.error_message();
  slow.TryCancel();
  while (reader->Read(&e)) {
  }
  reader->Finish();
}

// A client that stops reading for longer than stream_stall_s is cancelled by the server (it held
// a thread and the catalogue's memory until its deadline, possibly for ever).
TEST(MeasureStreaming, AClientThatStopsReadingIsCancelled) {
  auto core = std::make_shared<MockCore>();
  TestServer ts(
      core, [](ServiceEnv& env) { env.limits.stream_stall_s = 0.5; }, /*tcp=*/true);
  const fs::path img = ts.root() / "img.fits";
  std::ofstream(img) << "x";
  EXPECT_CALL(*core, measure(_)).WillOnce(Invoke([](const pipeline::MeasureRequest&) { return rows_outcome(2'000'000); }));
  auto stub = ts.stub();
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
  auto reader = stub->MeasureImage(&ctx, request_for(img));
  v1::MeasureEvent e;
  bool schema = false;
  while (!schema && reader->Read(&e)) schema = e.has_schema();
  ASSERT_TRUE(schema);
  std::this_thread::sleep_for(std::chrono::milliseconds(2500));  // > stream_stall_s
  std::size_t rows = 0;
  bool summary = false;
  while (reader->Read(&e)) {
    if (e.has_batch()) rows += static_cast<std::size_t>(e.batch().n_rows());
    summary = summary || e.has_summary();
  }
  const grpc::Status st = reader->Finish();
  EXPECT_FALSE(summary);
  EXPECT_LT(rows, 2'000'000u);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::CANCELLED) << st.error_message();
}

}  // namespace
}  // namespace anacal::server::testing
