// SimulationService: handlers against a mocked core (in process) and a tiny real simulation over
// loopback whose streamed bytes equal the pipeline's own files apart from DATE/CHECKSUM.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <map>
#include <thread>

#include "anacal/core/error.h"
#include "anacal/core/sha256.h"
#include "simulation_service.h"
#include "service_fixture.h"

namespace anacal::server {
namespace {

using namespace anacal::server::testing;
using ::testing::_;

pipeline::SimulationResult fake_result(std::int64_t n) {
  pipeline::SimulationResult r;
  r.image = core::ImageD(n, n);
  for (std::int64_t y = 0; y < n; ++y)
    for (std::int64_t x = 0; x < n; ++x) r.image(y, x) = 0.01 * static_cast<double>(x + 3 * y);
  r.header.set("SIMKIND", "cluster", "fake");
  r.sources = 7;
  r.rendered = 5;
  r.in_field = 4;
  return r;
}

struct Streamed {
  grpc::Status status;
  std::vector<v1::SimulateEvent> events;
  std::map<std::string, std::string> files;  // name -> bytes
  std::map<std::string, std::string> sha;    // name -> sha256 of the last chunk
};

Streamed simulate(const std::shared_ptr<grpc::Channel>& channel, const v1::SimulateFieldRequest& req,
                  const std::string& cancel_at_stage = "") {
  auto stub = v1::SimulationService::NewStub(channel);
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
  auto reader = stub->SimulateField(&ctx, req);
  Streamed out;
  v1::SimulateEvent e;
  while (reader->Read(&e)) {
    out.events.push_back(e);
    if (e.has_file()) {
      auto& bytes = out.files[e.file().name()];
      EXPECT_EQ(e.file().offset(), static_cast<std::int64_t>(bytes.size()));
      bytes += e.file().data();
      if (e.file().last()) {
        out.sha[e.file().name()] = e.file().sha256();
        EXPECT_EQ(e.file().total_bytes(), static_cast<std::int64_t>(bytes.size()));
      }
    }
    if (!cancel_at_stage.empty() && e.has_progress() && e.progress().stage() == cancel_at_stage) ctx.TryCancel();
  }
  out.status = reader->Finish();
  return out;
}

// Its `simulate` calls make their own stubs (the in-process or the loopback channel).
class SimulationServiceTest : public ServiceFixture<SimulationServiceImpl, v1::SimulationService> {
 protected:
  void SetUp() override {
    make_test_env("sim");
    env->limits.chunk_bytes = 4096;
    core = std::make_shared<MockSimulationCore>();
    serve(std::make_unique<SimulationServiceImpl>(*env, core));
  }
  std::shared_ptr<MockSimulationCore> core;
};

v1::SimulateFieldRequest small_cluster(std::int64_t size) {
  v1::SimulateFieldRequest r;
  r.set_request_id("sim-1");
  r.mutable_field()->set_size(size);
  r.mutable_cluster()->set_mass(5e14);
  return r;
}

TEST_F(SimulationServiceTest, StreamsTheImageInChunksWithItsSha256AndRemovesTheTemporaries) {
  pipeline::SimulationRequest seen;
  EXPECT_CALL(*core, simulate(_)).WillOnce([&](const pipeline::SimulationRequest& r) {
    seen = r;
    return fake_result(100);
  });
  const Streamed s = simulate(server->in_process(), small_cluster(100));
  ASSERT_TRUE(s.status.ok()) << s.status.error_message();
  EXPECT_EQ(seen.size, 100);
  EXPECT_EQ(seen.mass, 5e14);
  EXPECT_EQ(seen.z_lens, 0.25);  // proto 0 = the CLI default
  EXPECT_EQ(seen.noise_sigma, 0.59574);
  EXPECT_GE(seen.threads, 1);
  ASSERT_EQ(s.files.count("image"), 1u);
  const std::string& bytes = s.files.at("image");
  EXPECT_EQ(bytes.size() % 2880, 0u);
  EXPECT_EQ(bytes.substr(0, 6), "SIMPLE");
  EXPECT_EQ(s.sha.at("image"), core::sha256_hex(bytes));
  int chunks = 0;
  for (const auto& e : s.events)
    if (e.has_file()) {
      ++chunks;
      EXPECT_LE(e.file().data().size(), 4096u);
      EXPECT_EQ(e.file().file_name(), "simulation.fits");
    }
  EXPECT_GT(chunks, 5);
  ASSERT_TRUE(s.events.back().has_summary());
  EXPECT_EQ(s.events.back().summary().sources(), 7);
  EXPECT_EQ(s.events.back().summary().rendered(), 5);
  EXPECT_EQ(s.events.back().request_id(), "sim-1");
  EXPECT_TRUE(s.events.front().has_progress());
  EXPECT_TRUE(fs::is_empty(env->spool_dir));
}

TEST_F(SimulationServiceTest, RefusesMorePixelsThanTheLimitBeforeAnyWork) {
  env->limits.max_pixels = 100 * 100;
  EXPECT_CALL(*core, simulate(_)).Times(0);
  const Streamed s = simulate(server->in_process(), small_cluster(200));
  EXPECT_EQ(s.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(s.status.error_message(), ::testing::HasSubstr("size"));
}

TEST_F(SimulationServiceTest, BadFieldValuesAreInvalidArgumentNamingTheField) {
  EXPECT_CALL(*core, simulate(_)).Times(0);
  auto r = small_cluster(100);
  r.mutable_field()->set_rotation(3);
  const Streamed s = simulate(server->in_process(), r);
  EXPECT_EQ(s.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(s.status.error_message(), ::testing::HasSubstr("rotation"));
  v1::SimulateFieldRequest none;
  EXPECT_EQ(simulate(server->in_process(), none).status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
}

TEST_F(SimulationServiceTest, TwinAndShearSignReachTheCoreAndBadOnesAreRefused) {
  // FieldSpec.twin / shear_sign (21, 22): unset is the scene twin with +1, as before they existed.
  std::vector<pipeline::SimulationRequest> seen;
  EXPECT_CALL(*core, simulate(_)).Times(2).WillRepeatedly([&](const pipeline::SimulationRequest& r) {
    seen.push_back(r);
    return fake_result(64);
  });
  auto r = small_cluster(64);
  ASSERT_TRUE(simulate(server->in_process(), r).status.ok());
  r.mutable_field()->set_twin(v1::TWIN_SHAPE);
  r.mutable_field()->set_rotation(1);
  r.mutable_field()->set_shear_sign(-1);
  ASSERT_TRUE(simulate(server->in_process(), r).status.ok());
  ASSERT_EQ(seen.size(), 2u);
  EXPECT_EQ(seen[0].twin, "scene");
  EXPECT_EQ(seen[0].shear_sign, 1);
  EXPECT_EQ(seen[1].twin, "shape");
  EXPECT_EQ(seen[1].shear_sign, -1);
  EXPECT_EQ(seen[1].rotation, 1);

  r.mutable_field()->set_shear_sign(2);
  Streamed s = simulate(server->in_process(), r);
  EXPECT_EQ(s.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(s.status.error_message(), ::testing::HasSubstr("shear_sign"));
  r.mutable_field()->set_shear_sign(-1);
  r.mutable_field()->set_twin(static_cast<v1::Twin>(9));
  s = simulate(server->in_process(), r);
  EXPECT_EQ(s.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(s.status.error_message(), ::testing::HasSubstr("field.twin"));
}

TEST_F(SimulationServiceTest, WritesUnderTheAllowedRootsOnlyAndNeverOverwritesUnasked) {
  EXPECT_CALL(*core, simulate(_)).WillRepeatedly([](const pipeline::SimulationRequest&) { return fake_result(64); });
  auto r = small_cluster(64);
  r.mutable_output()->set_server_output_path((base / "spool").string());
  EXPECT_EQ(simulate(server->in_process(), r).status.error_code(), grpc::StatusCode::PERMISSION_DENIED);

  r.mutable_output()->set_server_output_path((base / "root").string());
  r.set_output_stem("field_a");
  const Streamed s = simulate(server->in_process(), r);
  ASSERT_TRUE(s.status.ok()) << s.status.error_message();
  EXPECT_TRUE(s.files.empty());
  ASSERT_EQ(s.events.back().summary().server_paths_size(), 1);
  EXPECT_TRUE(fs::exists(base / "root" / "field_a.fits"));
  EXPECT_EQ(simulate(server->in_process(), r).status.error_code(), grpc::StatusCode::ALREADY_EXISTS);
  r.mutable_output()->set_overwrite(true);
  EXPECT_TRUE(simulate(server->in_process(), r).status.ok());
  r.set_output_stem("../escape");
  EXPECT_EQ(simulate(server->in_process(), r).status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
}

TEST_F(SimulationServiceTest, ClientCancellationReachesTheCoreStopToken) {
  std::atomic<bool> stopped{false};
  EXPECT_CALL(*core, simulate(_)).WillOnce([&](const pipeline::SimulationRequest& r) {
    for (int i = 0; i < 500 && !r.stop.stop_requested(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    stopped = r.stop.stop_requested();
    core::fail(core::ErrorCode::kCancelled, "stopped");
    return pipeline::SimulationResult{};
  });
  const Streamed s = simulate(server->in_process(), small_cluster(100), /*cancel_at_stage=*/"simulate");
  EXPECT_EQ(s.status.error_code(), grpc::StatusCode::CANCELLED);
  for (int i = 0; i < 200 && !stopped; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_TRUE(stopped.load());
}

// The real pipeline over loopback: streamed bytes == the files simulate --local writes.
TEST(SimulationLoopback, StreamedFilesEqualThePipelineFilesApartFromDateAndChecksums) {
  const fs::path base = fresh_dir("simloop");
  auto env = make_env(base);
  SimulationServiceImpl service(*env);
  auto server = start_server({&service});

  v1::SimulateFieldRequest req;
  req.set_request_id("tiny");
  auto* f = req.mutable_field();
  f->set_size(96);
  f->set_seed(3);
  f->set_layout(v1::LAYOUT_GRID);
  f->set_spacing(6);
  f->set_population(v1::POPULATION_FIXED);
  f->set_truth(true);
  f->set_psf_image(true);
  f->set_noise_image(true);
  f->set_noise_sigma(0.1);
  auto* c = req.mutable_constant_shear();
  c->set_g(0.02);
  c->set_component(2);
  c->set_sign("-");
  req.set_threads(1);
  const Streamed s = simulate(server->loopback(), req);
  ASSERT_TRUE(s.status.ok()) << s.status.error_message();

  pipeline::SimulationRequest local;
  local.kind = pipeline::SimulationKind::kConstantShear;
  local.size = 96;
  local.seed = 3;
  local.layout = "grid";
  local.spacing = 6;
  local.population = "fixed";
  local.truth = local.psf_image = local.noise_image = true;
  local.noise_sigma = 0.1;
  local.g = 0.02;
  local.component = 2;
  local.sign = "-";
  local.threads = 1;
  pipeline::SimulationPaths paths;
  paths.image = (base / "l.fits").string();
  paths.noise_image = (base / "l_noise.fits").string();
  paths.truth = (base / "l_truth.fits").string();
  paths.psf = (base / "l_psf.fits").string();
  pipeline::write_simulation(pipeline::simulate_field(local), paths);

  const std::map<std::string, std::string> expected = {
      {"image", paths.image}, {"noise_image", paths.noise_image}, {"truth", paths.truth}, {"psf", paths.psf}};
  ASSERT_EQ(s.files.size(), 4u);
  for (const auto& [name, path] : expected) {
    const std::string mine = read_file(path);
    ASSERT_EQ(s.files.at(name).size(), mine.size()) << name;
    EXPECT_TRUE(without_volatile_cards(s.files.at(name)) == without_volatile_cards(mine)) << name;
    EXPECT_FALSE(s.files.at(name) == std::string(mine.size(), '\0'));
  }
  EXPECT_EQ(s.events.back().summary().sources(), 9);  // a 3 x 3 grid (96 px, 6" spacing)
  server.reset();
  fs::remove_all(base);
}

}  // namespace
}  // namespace anacal::server
