// Measure jobs build their core request with the same prepare_measure() as MeasureImage
// (issue 12/14): every typed estimator field arrives (the job path dropped 11 of 16), the
// deprecated flat FPFS fields give the settings the fpfs message gives, paths with
// quotes or newlines arrive intact (the job path cut them at a quote and opened the prefix), and a
// PSF file named in the settings goes through the path policy.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <thread>

#include "anacal/config/config_builder.h"
#include "anacal/core/error.h"
#include "anacal/proto_convert/estimator.h"
#include "job_service.h"
#include "measure_request.h"
#include "service_fixture.h"

namespace anacal::server {
namespace {

using namespace anacal::server::testing;
using ::testing::_;
using ::testing::Invoke;

class MockMeasureCore : public MeasureCore {
 public:
  MOCK_METHOD(pipeline::MeasureOutcome, measure, (const pipeline::MeasureRequest&), (override));
};

pipeline::MeasureOutcome one_row() {
  pipeline::MeasureOutcome out;
  out.catalogue.add("x", std::vector<double>{1.0});
  out.process.detections = 1;
  return out;
}

class JobMeasureRequestTest : public ServiceFixture<JobServiceImpl, v1::JobService> {
 protected:
  void SetUp() override {
    make_test_env("jobmeasure");
    core = std::make_shared<MockMeasureCore>();
    JobCores cores;
    cores.measure = core;
    serve(std::make_unique<JobServiceImpl>(*env, cores));
    connect_in_process();
    image = base / "root" / "img.fits";
    std::ofstream(image) << "x";
  }
  v1::Job run(const v1::SubmitJobRequest& r) {
    grpc::ClientContext ctx;
    v1::Job job;
    EXPECT_TRUE(stub->SubmitJob(&ctx, r, &job).ok());
    for (int i = 0; i < 1000; ++i) {
      grpc::ClientContext c;
      v1::GetJobRequest g;
      g.set_job_id(job.job_id());
      stub->GetJob(&c, g, &job);
      if (job.state() == v1::JOB_STATE_SUCCEEDED || job.state() == v1::JOB_STATE_FAILED ||
          job.state() == v1::JOB_STATE_CANCELLED)
        break;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return job;
  }
  v1::SubmitJobRequest measure_job(const std::string& id) {
    v1::SubmitJobRequest r;
    r.set_request_id(id);
    r.mutable_measure()->mutable_image()->set_server_path(image.string());
    r.mutable_measure()->set_renoise(v1::RENOISE_MODE_NONE);
    return r;
  }
  std::shared_ptr<MockMeasureCore> core;
  fs::path image;
};

TEST_F(JobMeasureRequestTest, EveryTypedEstimatorFieldReachesTheCoreAsInMeasureImage) {
  std::vector<pipeline::MeasureRequest> seen;
  EXPECT_CALL(*core, measure(_)).WillOnce(Invoke([&](const pipeline::MeasureRequest& r) {
    seen.push_back(r);
    return one_row();
  }));
  v1::SubmitJobRequest r = measure_job("typed");
  auto* e = r.mutable_measure()->mutable_estimator();
  v1::FpfsSettings* f = e->mutable_fpfs();
  f->set_preset(v1::ESTIMATOR_PRESET_PAPER_TABLE1);
  f->set_npix(48);
  f->set_sigma_shapelets(0.45);
  f->set_kmax_thres(1e-10);
  f->set_bound(30);
  f->set_fthres(7.5);
  f->set_pthres(0.1);
  f->set_snr_min(6.5);
  f->set_r2_min(0.06);
  f->set_omega_r2(4.0);
  f->set_v_min(0.4);
  f->set_omega_v(0.8);
  f->set_c0(7.0);
  f->set_m00_max(400);
  f->set_sigma_shapelets1(0.6);
  f->set_sigma_shapelets2(0.7);
  f->set_threshold_units(v1::FPFS_THRESHOLD_UNITS_ABSOLUTE);
  e->set_mag_zero(27);
  e->set_noise_variance(0.3);
  e->set_pixel_scale(0.168);
  const v1::Job job = run(r);
  ASSERT_EQ(job.state(), v1::JOB_STATE_SUCCEEDED) << job.error().message();
  ASSERT_EQ(seen.size(), 1u);
  const config::Settings& s = seen[0].settings;
  EXPECT_EQ(s.fpfs.preset, "paper_table1");
  EXPECT_EQ(s.fpfs.npix, 48);
  EXPECT_DOUBLE_EQ(s.fpfs.sigma_shapelets, 0.45);
  EXPECT_DOUBLE_EQ(s.fpfs.kmax_thres, 1e-10);
  EXPECT_EQ(s.fpfs.bound, 30);
  EXPECT_DOUBLE_EQ(s.fpfs.fthres, 7.5);
  EXPECT_DOUBLE_EQ(s.fpfs.pthres, 0.1);
  EXPECT_DOUBLE_EQ(s.fpfs.snr_min, 6.5);
  EXPECT_DOUBLE_EQ(s.fpfs.r2_min, 0.06);
  EXPECT_DOUBLE_EQ(s.fpfs.omega_r2, 4.0);
  EXPECT_DOUBLE_EQ(s.fpfs.v_min, 0.4);
  EXPECT_DOUBLE_EQ(s.fpfs.omega_v, 0.8);
  EXPECT_DOUBLE_EQ(s.fpfs.c0, 7.0);
  ASSERT_TRUE(s.fpfs.m00_max.has_value());
  EXPECT_DOUBLE_EQ(*s.fpfs.m00_max, 400);
  EXPECT_DOUBLE_EQ(s.fpfs.sigma_shapelets1, 0.6);
  EXPECT_DOUBLE_EQ(s.fpfs.sigma_shapelets2, 0.7);
  EXPECT_EQ(s.fpfs.threshold_units, config::ThresholdUnits::kAbsolute);  // paper_table1's sigma replaced
  EXPECT_DOUBLE_EQ(s.observation.mag_zero, 27);
  EXPECT_DOUBLE_EQ(s.observation.noise_variance.value_or(0), 0.3);
  EXPECT_DOUBLE_EQ(s.observation.pixel_scale.value_or(0), 0.168);
  // The very settings MeasureImage would build, and the summary says so.
  EXPECT_EQ(config::settings_sha256(s), config::settings_sha256(proto_convert::layered_settings(env->default_settings, *e)));
  EXPECT_EQ(job.measure_summary().settings_sha256(), config::settings_sha256(s));
}

// A client that predates EstimatorConfig.fpfs (the flat fields 1-14, now deprecated) gets the
// settings, and the settings_sha256, that the fpfs message gives for the same values.
TEST_F(JobMeasureRequestTest, DeprecatedFlatFieldsGiveTheSettingsOfTheFpfsMessage) {
  std::vector<pipeline::MeasureRequest> seen;
  EXPECT_CALL(*core, measure(_)).Times(2).WillRepeatedly(Invoke([&](const pipeline::MeasureRequest& r) {
    seen.push_back(r);
    return one_row();
  }));
  v1::SubmitJobRequest flat = measure_job("flat");
  v1::SubmitJobRequest typed = measure_job("fpfs");
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"
  auto* e = flat.mutable_measure()->mutable_estimator();
  e->set_preset(v1::ESTIMATOR_PRESET_PAPER_TABLE1);
  e->set_snr_min(6.5);
  e->set_m00_max(-1);
#pragma GCC diagnostic pop
  auto* f = typed.mutable_measure()->mutable_estimator()->mutable_fpfs();
  f->set_preset(v1::ESTIMATOR_PRESET_PAPER_TABLE1);
  f->set_snr_min(6.5);
  f->set_m00_max(-1);
  const v1::Job a = run(flat);
  const v1::Job b = run(typed);
  ASSERT_EQ(a.state(), v1::JOB_STATE_SUCCEEDED) << a.error().message();
  ASSERT_EQ(b.state(), v1::JOB_STATE_SUCCEEDED) << b.error().message();
  ASSERT_EQ(seen.size(), 2u);
  EXPECT_EQ(seen[0].settings.fpfs.preset, "paper_table1");
  EXPECT_DOUBLE_EQ(seen[0].settings.fpfs.snr_min, 6.5);
  EXPECT_FALSE(seen[0].settings.fpfs.m00_max.has_value());
  EXPECT_EQ(config::settings_sha256(seen[0].settings), config::settings_sha256(seen[1].settings));
  EXPECT_EQ(a.measure_summary().settings_sha256(), b.measure_summary().settings_sha256());
}

TEST_F(JobMeasureRequestTest, PsfPathWithAQuoteOrNewlineArrivesIntact) {
  const fs::path odd = base / "root" / "it's a\npsf.fits";
  std::ofstream(odd) << "x";
  std::vector<std::string> seen;
  EXPECT_CALL(*core, measure(_)).WillOnce(Invoke([&](const pipeline::MeasureRequest& r) {
    seen.push_back(r.settings.observation.psf.file);
    return one_row();
  }));
  v1::SubmitJobRequest r = measure_job("quote");
  r.mutable_measure()->mutable_psf()->set_model(v1::PSF_MODEL_IMAGE);
  r.mutable_measure()->mutable_psf()->mutable_image()->set_server_path(odd.string());
  const v1::Job job = run(r);
  ASSERT_EQ(job.state(), v1::JOB_STATE_SUCCEEDED) << job.error().message();
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(seen[0], fs::canonical(odd).string());
}

TEST_F(JobMeasureRequestTest, PsfFileInSettingsOutsideTheRootsFailsTheJob) {
  EXPECT_CALL(*core, measure(_)).Times(0);
  fs::create_directories(base / "outside");
  const fs::path psf = base / "outside" / "psf.fits";
  std::ofstream(psf) << "x";
  v1::SubmitJobRequest r = measure_job("outside");
  r.mutable_measure()->mutable_estimator()->add_overrides("observation.psf.model=image");
  r.mutable_measure()->mutable_estimator()->add_overrides("observation.psf.file=" + psf.string());
  const v1::Job job = run(r);
  EXPECT_EQ(job.state(), v1::JOB_STATE_FAILED);
  EXPECT_EQ(job.error().code(), grpc::StatusCode::PERMISSION_DENIED) << job.error().message();
  // A symlink under the root pointing out of it, given through the settings, is refused too.
  fs::create_symlink(psf, base / "root" / "link.fits");
  v1::SubmitJobRequest l = measure_job("symlink");
  l.mutable_measure()->mutable_estimator()->add_overrides("observation.psf.model=image");
  l.mutable_measure()->mutable_estimator()->add_overrides("observation.psf.file=" + (base / "root" / "link.fits").string());
  const v1::Job linked = run(l);
  EXPECT_EQ(linked.state(), v1::JOB_STATE_FAILED);
  EXPECT_EQ(linked.error().code(), grpc::StatusCode::PERMISSION_DENIED) << linked.error().message();
}

TEST_F(JobMeasureRequestTest, OutputFormatEcsvAndTheOutputNeverReplacesAnInput) {
  EXPECT_CALL(*core, measure(_)).WillOnce(Invoke([](const pipeline::MeasureRequest&) { return one_row(); }));
  v1::SubmitJobRequest r = measure_job("ecsv");
  r.mutable_measure()->mutable_output()->set_format(v1::OUTPUT_FORMAT_ECSV);
  const v1::Job job = run(r);
  ASSERT_EQ(job.state(), v1::JOB_STATE_SUCCEEDED) << job.error().message();
  ASSERT_EQ(job.result_location_size(), 1);
  EXPECT_EQ(fs::path(job.result_location(0)).extension(), ".ecsv");

  v1::SubmitJobRequest same = measure_job("same");
  same.mutable_measure()->mutable_output()->set_server_output_path(image.string());
  same.mutable_measure()->mutable_output()->set_overwrite(true);
  const v1::Job refused = run(same);
  EXPECT_EQ(refused.state(), v1::JOB_STATE_FAILED);
  EXPECT_EQ(refused.error().code(), grpc::StatusCode::INVALID_ARGUMENT) << refused.error().message();
  std::ifstream in(image);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), "x");
}

// MeasureImageRequest.psf_grid (field 14): the typed layout and the cube reach the core as the
// typed grid (the cube through the path policy, as every input), a bad layout is refused with
// --psf-grid's message before the core runs, and the output may not replace the cube.
TEST_F(JobMeasureRequestTest, PsfGridReachesTheCoreWithItsCubeThroughThePathPolicy) {
  const fs::path cube = base / "root" / "cube.fits";
  std::ofstream(cube) << "x";
  std::vector<pipeline::MeasureRequest> seen;
  EXPECT_CALL(*core, measure(_)).WillOnce(Invoke([&](const pipeline::MeasureRequest& r) {
    seen.push_back(r);
    return one_row();
  }));
  auto with_grid = [&](const std::string& id, const fs::path& cube_path) {
    v1::SubmitJobRequest r = measure_job(id);
    v1::PsfGrid* g = r.mutable_measure()->mutable_psf_grid();
    g->mutable_cube()->set_server_path(cube_path.string());
    for (double e : {-0.5, 300.0, 1023.5}) g->add_x_edges(e);
    for (double e : {-0.5, 200.0, 600.0, 1023.5}) g->add_y_edges(e);
    g->set_layout_file_name("dir/grid.json");
    g->set_layout_sha256(std::string(64, 'a'));
    return r;
  };
  const v1::Job job = run(with_grid("grid", cube));
  ASSERT_EQ(job.state(), v1::JOB_STATE_SUCCEEDED) << job.error().message();
  ASSERT_EQ(seen.size(), 1u);
  const pipeline::MeasureRequest::TypedPsfGrid& t = seen[0].psf_grid_typed;
  EXPECT_TRUE(seen[0].psf_grid_path.empty());
  EXPECT_EQ(t.cube_path, fs::canonical(cube).string());
  EXPECT_EQ(t.layout.n_cells_x, 2);
  EXPECT_EQ(t.layout.n_cells_y, 3);
  EXPECT_EQ(t.layout.x_edges, (std::vector<double>{-0.5, 300.0, 1023.5}));
  EXPECT_EQ(t.origin.name, "dir/grid.json");
  EXPECT_EQ(t.origin.sha256, std::string(64, 'a'));

  fs::create_directories(base / "outside");
  std::ofstream(base / "outside" / "cube.fits") << "x";
  const v1::Job outside = run(with_grid("outside", base / "outside" / "cube.fits"));
  EXPECT_EQ(outside.state(), v1::JOB_STATE_FAILED);
  EXPECT_EQ(outside.error().code(), grpc::StatusCode::PERMISSION_DENIED) << outside.error().message();

  v1::SubmitJobRequest bad = with_grid("bad", cube);
  bad.mutable_measure()->mutable_psf_grid()->set_x_edges(1, 2000.0);
  const v1::Job refused = run(bad);
  EXPECT_EQ(refused.state(), v1::JOB_STATE_FAILED);
  EXPECT_EQ(refused.error().code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(refused.error().message(), ::testing::HasSubstr("PSF grid dir/grid.json: x_edges must be strictly increasing"));

  v1::SubmitJobRequest sha = with_grid("sha", cube);
  sha.mutable_measure()->mutable_psf_grid()->set_layout_sha256("xyz");
  EXPECT_EQ(run(sha).error().code(), grpc::StatusCode::INVALID_ARGUMENT);

  v1::SubmitJobRequest onto = with_grid("onto", cube);
  onto.mutable_measure()->mutable_output()->set_server_output_path(cube.string());
  onto.mutable_measure()->mutable_output()->set_overwrite(true);
  const v1::Job replaced = run(onto);
  EXPECT_EQ(replaced.state(), v1::JOB_STATE_FAILED);
  EXPECT_EQ(replaced.error().code(), grpc::StatusCode::INVALID_ARGUMENT) << replaced.error().message();
}

}  // namespace
}  // namespace anacal::server
