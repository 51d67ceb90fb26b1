// MeasurementService handlers against a mocked core, through the in-process channel.
#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <thread>

#include "anacal/proto_convert/estimator.h"
#include "anacal/io/table.h"
#include "measure_test_support.h"

namespace anacal::server::testing {
namespace {

using ::testing::_;
using ::testing::HasSubstr;
using ::testing::Invoke;
using ::testing::Return;
namespace fs = std::filesystem;

pipeline::MeasureOutcome fake_outcome(std::size_t rows) {
  pipeline::MeasureOutcome out;
  std::vector<double> x(rows), w(rows);
  std::vector<float> f(rows);
  std::vector<std::int32_t> n(rows);
  std::vector<std::int64_t> id(rows);
  std::vector<bool> flag(rows);
  for (std::size_t i = 0; i < rows; ++i) {
    x[i] = 0.5 * static_cast<double>(i) + 1e-9;
    w[i] = std::sin(static_cast<double>(i));
    f[i] = static_cast<float>(i) / 3.0f;
    n[i] = -static_cast<std::int32_t>(i);
    id[i] = static_cast<std::int64_t>(i) * 1'000'000'007LL;
    flag[i] = i % 3 == 0;
  }
  out.catalogue.add("x", x, "pix", "column");
  out.catalogue.add("fpfs_w", w);
  out.catalogue.add("f", f);
  out.catalogue.add("n", n);
  out.catalogue.add("id", id);
  out.catalogue.add("flag", flag);
  out.catalogue.header().set("IMAGE", "spool-name.fits", "measured image");
  out.catalogue.header().set("SNR_MIN", 12.0, "cut");
  out.nx = 64;
  out.ny = 32;
  out.process.detections = rows;
  out.process.threads = 1;
  out.warnings = {"a warning"};
  return out;
}

std::string tiny_fits(const fs::path& dir) {
  io::Header h;
  h.set("PIXSCALE", 0.2);
  core::ImageD im(16, 16, 1.0);
  const fs::path p = dir / "tiny.fits";
  io::write_image(p.string(), im, h);
  return read_bytes(p);
}

v1::MeasureImageRequest path_request(const fs::path& p) {
  v1::MeasureImageRequest req;
  req.set_request_id("r1");
  req.mutable_image()->set_server_path(p.string());
  return req;
}

std::vector<double> column_f8(const Events& ev, int col, bool raw) {
  std::vector<double> v;
  for (const auto& e : ev.all) {
    if (!e.has_batch()) continue;
    const auto& c = e.batch().columns(col);
    if (raw) {
      const std::string& b = c.raw_le();
      const std::size_t n = b.size() / 8;
      const std::size_t at = v.size();
      v.resize(at + n);
      std::memcpy(v.data() + at, b.data(), b.size());
    } else {
      v.insert(v.end(), c.f8().values().begin(), c.f8().values().end());
    }
  }
  return v;
}

TEST(MeasureHandler, StreamsSchemaThenBatchesThenSummaryWithinBatchBytes) {
  auto core = std::make_shared<MockCore>();
  TestServer ts(core);
  const fs::path img = ts.root() / "img.fits";
  std::ofstream(img) << "x";
  const auto outcome = fake_outcome(5000);
  EXPECT_CALL(*core, measure(_)).WillOnce(Return(outcome));
  auto req = path_request(img);
  req.mutable_output()->set_batch_bytes(16 << 10);
  const Events ev = measure(*ts.stub(), req);
  ASSERT_TRUE(ev.status.ok()) << ev.status.error_message();
  // Order: [log|progress]* schema batch* summary.
  std::size_t i = 0;
  while (i < ev.all.size() && (ev.all[i].has_progress() || ev.all[i].has_log())) ++i;
  ASSERT_LT(i, ev.all.size());
  ASSERT_TRUE(ev.all[i].has_schema());
  const auto& schema = ev.all[i].schema();
  EXPECT_EQ(schema.total_rows(), 5000);
  ASSERT_EQ(schema.columns_size(), 6);
  EXPECT_EQ(schema.columns(0).name(), "x");
  EXPECT_EQ(schema.columns(0).unit(), "pix");
  EXPECT_EQ(schema.columns(2).dtype(), v1::DATA_TYPE_FLOAT32);
  EXPECT_EQ(schema.columns(4).dtype(), v1::DATA_TYPE_INT64);
  EXPECT_EQ(schema.columns(5).dtype(), v1::DATA_TYPE_BOOL);
  std::int64_t next_row = 0;
  int batches = 0;
  for (++i; i < ev.all.size() && ev.all[i].has_batch(); ++i) {
    const auto& b = ev.all[i].batch();
    EXPECT_EQ(b.first_row(), next_row);
    EXPECT_LE(ev.all[i].ByteSizeLong(), static_cast<std::size_t>(16 << 10));
    ASSERT_EQ(b.columns_size(), 6);
    EXPECT_EQ(b.columns(5).b1().values_size(), b.n_rows());
    next_row += b.n_rows();
    ++batches;
  }
  EXPECT_EQ(next_row, 5000);
  EXPECT_GT(batches, 10);
  while (i < ev.all.size() && ev.all[i].has_progress()) ++i;
  ASSERT_EQ(i + 1, ev.all.size());
  ASSERT_TRUE(ev.all[i].has_summary());
  EXPECT_EQ(ev.all[i].summary().detections(), 5000);
  EXPECT_EQ(ev.all[i].request_id(), "r1");
  // Values survive the encoding exactly.
  const auto x = column_f8(ev, 0, false);
  ASSERT_EQ(x.size(), 5000u);
  EXPECT_EQ(x, std::get<std::vector<double>>(outcome.catalogue.at("x").data));
  std::vector<std::int64_t> ids;
  for (const auto& e : ev.all)
    if (e.has_batch()) ids.insert(ids.end(), e.batch().columns(4).i8().values().begin(), e.batch().columns(4).i8().values().end());
  EXPECT_EQ(ids, std::get<std::vector<std::int64_t>>(outcome.catalogue.at("id").data));
}

// The core's per-stage counts reach the client as progress events while it works.
TEST(MeasureHandler, CoreProgressBecomesProgressEvents) {
  auto core = std::make_shared<MockCore>();
  TestServer ts(core);
  const fs::path img = ts.root() / "img.fits";
  std::ofstream(img) << "x";
  EXPECT_CALL(*core, measure(_)).WillOnce(Invoke([](const pipeline::MeasureRequest& r) {
    EXPECT_NE(r.progress, nullptr);
    if (r.progress) {
      r.progress->begin("detection", 64);
      r.progress->advance(16);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(800));  // the handler reports every 0.5 s
    return fake_outcome(3);
  }));
  const Events ev = measure(*ts.stub(), path_request(img));
  ASSERT_TRUE(ev.status.ok()) << ev.status.error_message();
  bool seen = false;
  for (const auto& e : ev.all)
    if (e.has_progress() && e.progress().stage() == "detection")
      seen = seen || (e.progress().done() == 16 && e.progress().total() == 64);
  EXPECT_TRUE(seen);
}

// The memory estimate is checked before any work (docs/design/service.md §4) and is what a dry run reports.
TEST(MeasureHandler, MemoryBudgetAndDryRun) {
  auto core = std::make_shared<MockCore>();
  TestServer ts(core, [](ServiceEnv& env) { env.limits.max_request_bytes = 1000; });
  const fs::path img = ts.root() / "img.fits";
  std::ofstream(img) << "x";
  core->next_estimate.nx = 40;
  core->next_estimate.ny = 30;
  core->next_estimate.image = 600;
  core->next_estimate.noise = 300;
  EXPECT_CALL(*core, measure(_)).Times(0);
  auto req = path_request(img);
  req.set_dry_run(true);
  const Events dry = measure(*ts.stub(), req);
  ASSERT_TRUE(dry.status.ok()) << dry.status.error_message();
  ASSERT_NE(dry.summary(), nullptr);
  EXPECT_EQ(dry.summary()->memory_estimate_bytes(), 900);
  EXPECT_EQ(dry.summary()->nx(), 40);
  EXPECT_EQ(dry.summary()->ny(), 30);
  core->next_estimate.catalogue = 200;  // 1100 > 1000
  const Events over = measure(*ts.stub(), path_request(img));
  EXPECT_EQ(over.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(over.status.error_message().find("max_request_bytes 1000"), std::string::npos) << over.status.error_message();
}

TEST(MeasureHandler, RawColumnsAndColumnSubset) {
  auto core = std::make_shared<MockCore>();
  TestServer ts(core);
  const fs::path img = ts.root() / "img.fits";
  std::ofstream(img) << "x";
  const auto outcome = fake_outcome(3000);
  EXPECT_CALL(*core, measure(_)).WillRepeatedly(Return(outcome));
  auto req = path_request(img);
  req.mutable_output()->set_raw_columns(true);
  req.mutable_output()->add_columns("fpfs_w");
  req.mutable_output()->add_columns("flag");
  const Events ev = measure(*ts.stub(), req);
  ASSERT_TRUE(ev.status.ok()) << ev.status.error_message();
  ASSERT_EQ(ev.schema()->columns_size(), 2);
  EXPECT_EQ(column_f8(ev, 0, true), std::get<std::vector<double>>(outcome.catalogue.at("fpfs_w").data));
  std::string flags;
  for (const auto& e : ev.all)
    if (e.has_batch()) flags += e.batch().columns(1).raw_le();
  ASSERT_EQ(flags.size(), 3000u);
  EXPECT_EQ(flags[0], 1);
  EXPECT_EQ(flags[1], 0);

  req.mutable_output()->add_columns("nope");
  const Events bad = measure(*ts.stub(), req);
  EXPECT_EQ(bad.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(bad.status.error_message().find("nope"), std::string::npos);
}

TEST(MeasureHandler, SettingsLayerOverTheServerDefaultsLikeTheCli) {
  auto core = std::make_shared<MockCore>();
  TestServer ts(core, [](ServiceEnv& env) { env.default_settings.fpfs.fthres = 9.5; });
  const fs::path img = ts.root() / "img.fits";
  std::ofstream(img) << "x";
  std::vector<pipeline::MeasureRequest> seen;
  EXPECT_CALL(*core, measure(_)).WillRepeatedly(Invoke([&](const pipeline::MeasureRequest& r) {
    seen.push_back(r);
    return fake_outcome(3);
  }));
  auto req = path_request(img);
  auto* e = req.mutable_estimator();
  e->add_yaml("fpfs:\n  snr_min: 10\n  c0: 5\n");
  e->add_overrides("c0=6");
  e->mutable_fpfs()->set_npix(48);
  req.mutable_psf()->set_model(v1::PSF_MODEL_GAUSSIAN);
  req.mutable_psf()->set_fwhm(0.7);
  req.set_renoise(v1::RENOISE_MODE_NONE);
  ASSERT_TRUE(measure(*ts.stub(), req).status.ok());
  ASSERT_EQ(seen.size(), 1u);
  const auto& s = seen[0].settings;
  EXPECT_EQ(s.fpfs.fthres, 9.5);  // server default kept
  EXPECT_EQ(s.fpfs.snr_min, 10);  // yaml
  EXPECT_EQ(s.fpfs.c0, 6);        // override beats yaml
  EXPECT_EQ(s.fpfs.npix, 48);     // typed field
  EXPECT_EQ(s.observation.psf.model, "gaussian");
  EXPECT_DOUBLE_EQ(s.observation.psf.fwhm, 0.7);
  EXPECT_EQ(seen[0].renoise, pipeline::RenoiseMode::kNone);
  EXPECT_EQ(seen[0].max_pixels, ts.env.limits.max_pixels);
  EXPECT_GE(seen[0].threads, 1);

  // A preset resets the fpfs block, including the server's changed default.
  v1::EstimatorConfig p;
  p.mutable_fpfs()->set_preset(v1::ESTIMATOR_PRESET_PAPER_TABLE1);
  const auto preset = proto_convert::layered_settings(ts.env.default_settings, p);
  EXPECT_EQ(preset.fpfs.preset, "paper_table1");
  EXPECT_EQ(preset.fpfs.fthres, config::fpfs_preset("paper_table1").fthres);
  // No request fields: exactly the defaults (same settings hash as the CLI's).
  EXPECT_EQ(config::settings_sha256(proto_convert::layered_settings(config::Settings{}, v1::EstimatorConfig())),
            config::settings_sha256(config::Settings{}));
  v1::EstimatorConfig bad;
  bad.add_overrides("no_such_key=1");
  EXPECT_THROW(proto_convert::layered_settings(config::Settings{}, bad), core::Error);
}

TEST(MeasureHandler, ServerPathsOutsideRootsMissingUploadsAndBadRequests) {
  auto core = std::make_shared<MockCore>();
  TestServer ts(core);
  EXPECT_CALL(*core, measure(_)).Times(0);
  auto stub = ts.stub();
  const fs::path out = ts.outside() / "img.fits";
  std::ofstream(out) << "x";
  EXPECT_EQ(measure(*stub, path_request(out)).status.error_code(), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_EQ(measure(*stub, path_request(ts.root() / ".." / "outside" / "img.fits")).status.error_code(),
            grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_EQ(measure(*stub, path_request(ts.root() / "missing.fits")).status.error_code(), grpc::StatusCode::NOT_FOUND);
  v1::MeasureImageRequest req;
  req.mutable_image()->set_upload_id("deadbeef");
  const Events ev = measure(*stub, req);
  EXPECT_EQ(ev.status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_NE(ev.status.error_message().find("deadbeef"), std::string::npos);
  EXPECT_EQ(measure(*stub, v1::MeasureImageRequest()).status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  auto bad_estimator = path_request(ts.root() / "missing.fits");
  std::ofstream(ts.root() / "in.fits") << "x";
  bad_estimator.mutable_image()->set_server_path((ts.root() / "in.fits").string());
  bad_estimator.mutable_estimator()->add_overrides("snr_min=-3");
  EXPECT_EQ(measure(*stub, bad_estimator).status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  auto out_path = path_request(ts.root() / "in.fits");
  out_path.mutable_output()->set_server_output_path((ts.outside() / "cat.fits").string());
  EXPECT_EQ(measure(*stub, out_path).status.error_code(), grpc::StatusCode::PERMISSION_DENIED);
}

TEST(MeasureHandler, CoreErrorsMapThroughTheStatusTableWithoutSpoolPaths) {
  auto core = std::make_shared<MockCore>();
  TestServer ts(core);
  std::string spool_path;
  EXPECT_CALL(*core, measure(_)).WillOnce(Invoke([&](const pipeline::MeasureRequest& r) -> pipeline::MeasureOutcome {
    spool_path = r.image_path;
    core::fail(core::ErrorCode::kResourceExhausted, r.image_path + ": image has too many pixels");
  }));
  auto stub = ts.stub();
  v1::UploadImageResponse up;
  ASSERT_TRUE(upload(*stub, tiny_fits(ts.dir.path()), "my_field.fits", &up).ok());
  v1::MeasureImageRequest req;
  req.mutable_image()->set_upload_id(up.upload_id());
  const Events ev = measure(*stub, req);
  EXPECT_EQ(ev.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(ev.status.error_message().find("my_field.fits"), std::string::npos) << ev.status.error_message();
  EXPECT_EQ(ev.status.error_message().find(spool_path), std::string::npos);
}

// The summary of an upload names the client's file, not the spool, in its PSF description and
// warnings, each warning once (MeasureImage filled the summary, then cleared and re-added them).
TEST(MeasureHandler, SummaryTextsNameTheClientFileNotTheSpoolOnce) {
  auto core = std::make_shared<MockCore>();
  TestServer ts(core);
  std::string spool_path;
  EXPECT_CALL(*core, measure(_)).WillOnce(Invoke([&](const pipeline::MeasureRequest& r) {
    spool_path = r.image_path;
    pipeline::MeasureOutcome out = fake_outcome(2);
    out.psf_description = "PSF of " + r.image_path;
    out.warnings = {r.image_path + ": no PIXSCALE", "plain warning"};
    return out;
  }));
  auto stub = ts.stub();
  v1::UploadImageResponse up;
  ASSERT_TRUE(upload(*stub, tiny_fits(ts.dir.path()), "my_field.fits", &up).ok());
  v1::MeasureImageRequest req;
  req.mutable_image()->set_upload_id(up.upload_id());
  const Events ev = measure(*stub, req);
  ASSERT_TRUE(ev.status.ok()) << ev.status.error_message();
  ASSERT_NE(ev.summary(), nullptr);
  const v1::MeasureSummary& s = *ev.summary();
  ASSERT_FALSE(spool_path.empty());
  EXPECT_EQ(s.psf_description(), "PSF of my_field.fits");
  ASSERT_EQ(s.warnings_size(), 2);
  EXPECT_EQ(s.warnings(0), "my_field.fits: no PIXSCALE");
  EXPECT_EQ(s.warnings(1), "plain warning");
}

TEST(Upload, StoresVerifiedFitsAndTheCatalogueNamesTheClientFile) {
  auto core = std::make_shared<MockCore>();
  TestServer ts(core);
  auto stub = ts.stub();
  const std::string bytes = tiny_fits(ts.dir.path());
  v1::UploadImageResponse up;
  const grpc::Status st = upload(*stub, bytes, "/home/me/field_7.fits", &up, {}, -1, 1000);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(up.bytes(), static_cast<std::int64_t>(bytes.size()));
  EXPECT_EQ(up.sha256(), core::sha256_hex(bytes));
  EXPECT_GT(up.expires_in_s(), 0);
  EXPECT_EQ(ts.service->spool().bytes_held(), static_cast<std::int64_t>(bytes.size()));
  std::string seen_path;
  EXPECT_CALL(*core, measure(_)).WillOnce(Invoke([&](const pipeline::MeasureRequest& r) {
    seen_path = r.image_path;
    EXPECT_EQ(read_bytes(r.image_path), bytes);
    EXPECT_EQ(r.image_sha256, core::sha256_hex(bytes));  // verified once, not hashed again
    return fake_outcome(4);
  }));
  v1::MeasureImageRequest req;
  req.mutable_image()->set_upload_id(up.upload_id());
  const Events ev = measure(*stub, req);
  ASSERT_TRUE(ev.status.ok()) << ev.status.error_message();
  EXPECT_EQ(fs::path(seen_path).parent_path(), ts.env.spool_dir);
  std::string image_card;
  for (const auto& c : ev.schema()->header())
    if (c.key() == "IMAGE") image_card = c.value();
  EXPECT_EQ(image_card, "field_7.fits");
  bool warned = false;
  for (const auto& e : ev.all) warned = warned || (e.has_log() && e.log().message() == "a warning");
  EXPECT_TRUE(warned);

  grpc::ClientContext ctx;
  v1::DeleteUploadRequest del;
  del.set_upload_id(up.upload_id());
  v1::DeleteUploadResponse dr;
  EXPECT_TRUE(stub->DeleteUpload(&ctx, del, &dr).ok());
  EXPECT_FALSE(fs::exists(seen_path));
  EXPECT_EQ(ts.service->spool().bytes_held(), 0);
  grpc::ClientContext ctx2;
  EXPECT_EQ(stub->DeleteUpload(&ctx2, del, &dr).error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(measure(*stub, req).status.error_code(), grpc::StatusCode::NOT_FOUND);
}

TEST(Upload, ChecksumSizeFormatAndLimitFailuresLeaveNothingBehind) {
  auto core = std::make_shared<MockCore>();
  TestServer ts(core, [](ServiceEnv& env) {
    env.limits.max_upload_bytes = 20000;
    env.limits.max_spool_bytes = 30000;
    env.limits.chunk_bytes = 4096;
  });
  auto stub = ts.stub();
  const std::string bytes = tiny_fits(ts.dir.path());  // 5760 bytes
  ASSERT_EQ(bytes.size() % 2880, 0u);
  EXPECT_EQ(upload(*stub, bytes, "a.fits", nullptr, std::string(64, '0'), -1, 4096).error_code(), grpc::StatusCode::DATA_LOSS);
  EXPECT_EQ(upload(*stub, bytes.substr(0, 3000), "a.fits", nullptr, {}, static_cast<std::int64_t>(bytes.size()), 4096)
                .error_code(),
            grpc::StatusCode::DATA_LOSS);  // stream ended early
  EXPECT_EQ(upload(*stub, bytes.substr(0, 3000), "a.fits", nullptr, {}, -1, 4096).error_code(),
            grpc::StatusCode::DATA_LOSS);  // a truncated FITS file (not whole 2880-byte blocks)
  EXPECT_EQ(upload(*stub, std::string(5760, 'z'), "a.txt", nullptr, {}, -1, 4096).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(upload(*stub, bytes, "a.fits", nullptr, {}, -1, 5000).error_code(), grpc::StatusCode::INVALID_ARGUMENT);  // chunk
  EXPECT_EQ(upload(*stub, std::string(25000, 'z'), "big.fits", nullptr, {}, -1, 4096).error_code(),
            grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(ts.service->spool().bytes_held(), 0);
  std::size_t files = 0;
  for (const auto& f : fs::directory_iterator(ts.env.spool_dir)) files += f.path().filename() != ".anacald-spool.lock";
  EXPECT_EQ(files, 0u);  // the spool's lock file aside
  // The spool cap counts what is held: five uploads fit, the sixth does not.
  for (int i = 0; i < 5; ++i) EXPECT_TRUE(upload(*stub, bytes, "a.fits", nullptr, {}, -1, 4096).ok());
  EXPECT_EQ(upload(*stub, bytes, "a.fits", nullptr, {}, -1, 4096).error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  // The header must come first.
  grpc::ClientContext ctx;
  v1::UploadImageResponse r;
  auto w = stub->UploadImage(&ctx, &r);
  v1::UploadImageRequest c;
  c.set_chunk("SIMPLE  =");
  w->Write(c);
  w->WritesDone();
  EXPECT_EQ(w->Finish().error_code(), grpc::StatusCode::INVALID_ARGUMENT);
}

// Clients that hash while sending put the SHA-256 in a trailer; it is checked like the header's.
TEST(Upload, TrailerCarriesTheChecksum) {
  auto core = std::make_shared<MockCore>();
  TestServer ts(core);
  auto stub = ts.stub();
  const std::string bytes = tiny_fits(ts.dir.path());
  const std::string sha = core::sha256_hex(bytes);
  const std::string upper = [&] {
    std::string u = sha;
    for (auto& ch : u) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
    return u;
  }();
  EXPECT_TRUE(upload_with_trailer(*stub, bytes, "", sha).ok());
  EXPECT_TRUE(upload_with_trailer(*stub, bytes, sha, upper).ok());  // both given, agreeing
  EXPECT_EQ(upload_with_trailer(*stub, bytes, "", std::string(64, 'a')).error_code(), grpc::StatusCode::DATA_LOSS);
  const grpc::Status none = upload_with_trailer(*stub, bytes, "", "");
  EXPECT_EQ(none.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(none.error_message().find("no SHA-256"), std::string::npos) << none.error_message();
  EXPECT_EQ(upload_with_trailer(*stub, bytes, sha, std::string(64, 'b')).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(upload_with_trailer(*stub, bytes, "", "xyz").error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(upload_with_trailer(*stub, bytes, "", sha, true).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(ts.service->spool().size(), 2u);
  EXPECT_EQ(ts.service->spool().bytes_held(), 2 * static_cast<std::int64_t>(bytes.size()));
}

TEST(Upload, ExpiredUploadsAreGone) {
  auto core = std::make_shared<MockCore>();
  TestServer ts(core, [](ServiceEnv& env) { env.limits.upload_ttl_s = 0; });
  auto stub = ts.stub();
  v1::UploadImageResponse up;
  ASSERT_TRUE(upload(*stub, tiny_fits(ts.dir.path()), "a.fits", &up).ok());
  EXPECT_CALL(*core, measure(_)).Times(0);
  v1::MeasureImageRequest req;
  req.mutable_image()->set_upload_id(up.upload_id());
  EXPECT_EQ(measure(*stub, req).status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(ts.service->spool().size(), 0u);
  EXPECT_EQ(ts.service->spool().bytes_held(), 0);
}

TEST(MeasureHandler, FitsOutputStreamsTheFileTheCliWouldWrite) {
  auto core = std::make_shared<MockCore>();
  TestServer ts(core, [](ServiceEnv& env) { env.limits.chunk_bytes = 8192; });
  const fs::path img = ts.root() / "img.fits";
  std::ofstream(img) << "x";
  const auto outcome = fake_outcome(2000);
  EXPECT_CALL(*core, measure(_)).WillRepeatedly(Return(outcome));
  for (const auto format : {v1::OUTPUT_FORMAT_FITS, v1::OUTPUT_FORMAT_ECSV}) {
    auto req = path_request(img);
    req.mutable_output()->set_format(format);
    const Events ev = measure(*ts.stub(), req);
    ASSERT_TRUE(ev.status.ok()) << ev.status.error_message();
    std::string bytes, sha;
    int chunks = 0;
    for (const auto& e : ev.all) {
      EXPECT_FALSE(e.has_batch());
      if (!e.has_file()) continue;
      EXPECT_EQ(e.file().offset(), static_cast<std::int64_t>(bytes.size()));
      EXPECT_LE(e.file().data().size(), 8192u);
      bytes += e.file().data();
      if (e.file().last()) sha = e.file().sha256();
      ++chunks;
    }
    EXPECT_GT(chunks, 1);
    EXPECT_EQ(sha, core::sha256_hex(bytes));
    ASSERT_TRUE(ev.summary());
    if (format == v1::OUTPUT_FORMAT_FITS) {
      const fs::path got = ts.dir.path() / "got.fits";
      std::ofstream(got, std::ios::binary) << bytes;
      const io::Table t = io::read_fits_table(got.string());
      EXPECT_EQ(t.as_double("fpfs_w"), outcome.catalogue.as_double("fpfs_w"));
      EXPECT_EQ(t.header().get_double("SNR_MIN"), 12.0);
      // The same bytes as writing the table locally, apart from the DATE card and checksums.
      const fs::path local = ts.dir.path() / "local.fits";
      io::write_fits_table(local.string(), outcome.catalogue);
      EXPECT_EQ(read_bytes(local).size(), bytes.size());
    } else {
      EXPECT_EQ(bytes.rfind("# %ECSV 1.0", 0), 0u);
    }
  }
  // Or written on the server below an allowed root.
  auto req = path_request(img);
  req.mutable_output()->set_server_output_path((ts.root() / "cat.fits").string());
  const Events ev = measure(*ts.stub(), req);
  ASSERT_TRUE(ev.status.ok()) << ev.status.error_message();
  EXPECT_TRUE(fs::exists(ts.root() / "cat.fits"));
  EXPECT_EQ(ev.summary()->server_output_path(), fs::canonical(ts.root() / "cat.fits").string());
  // An existing output without overwrite is io::check_output_path's refusal, with the message the
  // CLI gives locally (prepare_measure had its own second "exists" check and message).
  const Events again = measure(*ts.stub(), req);
  EXPECT_EQ(again.status.error_code(), grpc::StatusCode::ALREADY_EXISTS);
  EXPECT_THAT(again.status.error_message(), HasSubstr("cat.fits: output file exists (overwrite not requested)"));
}

// A core that runs until its stop token trips, like the real one between tiles.
pipeline::MeasureOutcome wait_for_stop(const pipeline::MeasureRequest& r) {
  for (int i = 0; i < 3000 && !r.stop.stop_requested(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  core::fail(core::ErrorCode::kCancelled, "stopped");
}

TEST(MeasureHandler, ClientCancelReachesTheCoreAndTheServerKeepsServing) {
  auto core = std::make_shared<MockCore>();
  TestServer ts(core);
  const fs::path img = ts.root() / "img.fits";
  std::ofstream(img) << "x";
  std::atomic<bool> core_saw_stop{false};
  EXPECT_CALL(*core, measure(_))
      .WillOnce(Invoke([&](const pipeline::MeasureRequest& r) {
        try {
          return wait_for_stop(r);
        } catch (...) {
          core_saw_stop = r.stop.stop_requested();
          throw;
        }
      }))
      .WillOnce(Return(fake_outcome(5)));
  auto stub = ts.stub();
  grpc::ClientContext ctx;
  auto reader = stub->MeasureImage(&ctx, path_request(img));
  v1::MeasureEvent e;
  ASSERT_TRUE(reader->Read(&e));  // the first progress event: the core is running
  EXPECT_TRUE(e.has_progress());
  ctx.TryCancel();
  while (reader->Read(&e)) {
  }
  EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::CANCELLED);
  for (int i = 0; i < 300 && !core_saw_stop; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_TRUE(core_saw_stop);
  EXPECT_TRUE(measure(*stub, path_request(img)).status.ok());
}

TEST(MeasureHandler, DeadlineStopsTheCore) {
  auto core = std::make_shared<MockCore>();
  TestServer ts(core);
  const fs::path img = ts.root() / "img.fits";
  std::ofstream(img) << "x";
  EXPECT_CALL(*core, measure(_)).WillOnce(Invoke(wait_for_stop));
  const Events ev = measure(*ts.stub(), path_request(img), std::chrono::milliseconds(300));
  EXPECT_EQ(ev.status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
}

TEST(MeasureHandler, FullQueueIsResourceExhausted) {
  auto core = std::make_shared<MockCore>();
  TestServer ts(core, [](ServiceEnv& env) { env.admission = std::make_shared<Admission>(1, 0, 1); });
  const fs::path img = ts.root() / "img.fits";
  std::ofstream(img) << "x";
  std::atomic<bool> running{false};
  EXPECT_CALL(*core, measure(_)).WillOnce(Invoke([&](const pipeline::MeasureRequest& r) {
    running = true;
    return wait_for_stop(r);
  }));
  auto stub = ts.stub();
  grpc::ClientContext ctx;
  auto reader = stub->MeasureImage(&ctx, path_request(img));
  v1::MeasureEvent e;
  ASSERT_TRUE(reader->Read(&e));
  for (int i = 0; i < 500 && !running; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_TRUE(running);
  EXPECT_EQ(measure(*stub, path_request(img)).status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  ctx.TryCancel();
  while (reader->Read(&e)) {
  }
  reader->Finish();
}

}  // namespace
}  // namespace anacal::server::testing
