#pragma once
// The fixture the service tests share: a fresh directory with its ServiceEnv (make_test_env; adjust
// env before serve()), one service on a TestServer (serve) and a client stub over the in-process
// or the loopback channel (connect_*). TearDown stops the server, then the service, and removes
// the directory. Also the mocked simulation core of the JobService and SimulationService tests.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <utility>

#include "service_cores.h"
#include "test_env.h"

namespace anacal::server::testing {

class MockSimulationCore : public SimulationCore {
 public:
  MOCK_METHOD(pipeline::SimulationResult, simulate, (const pipeline::SimulationRequest&), (override));
};

// Impl: the service implementation (e.g. FitServiceImpl); Api: its generated service class (e.g.
// v1::FitService), whose Stub `stub` is.
template <class Impl, class Api>
class ServiceFixture : public ::testing::Test {
 protected:
  void make_test_env(const std::string& tag, int slots = 2, int max_queued = 4) {
    base = fresh_dir(tag);
    env = make_env(base, slots, max_queued);
  }
  void serve(std::unique_ptr<Impl> impl) {
    service = std::move(impl);
    server = start_server({service.get()});
  }
  void connect_in_process() { stub = Api::NewStub(server->in_process()); }
  void connect_loopback() { stub = Api::NewStub(server->loopback()); }
  void TearDown() override {
    server.reset();
    service.reset();
    fs::remove_all(base);
  }

  fs::path base;
  std::unique_ptr<ServiceEnv> env;
  std::unique_ptr<Impl> service;
  std::unique_ptr<TestServer> server;
  std::unique_ptr<typename Api::Stub> stub;
};

}  // namespace anacal::server::testing
