#include <gtest/gtest.h>

#include <stdexcept>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <future>
#include <thread>
#include <unistd.h>

#include "admission.h"
#include "call_stop.h"
#include "path_policy.h"
#include "service_env.h"
#include "error_code.h"

namespace anacal::server {
namespace {
namespace fs = std::filesystem;
using core::ErrorCode;

using anacal::testing::code_of;  // tests/support/error_code.h

class PathPolicyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    base = fs::temp_directory_path() / ("anacal_paths_" + std::to_string(::getpid()));
    fs::remove_all(base);
    fs::create_directories(base / "root" / "sub");
    fs::create_directories(base / "outside");
    std::ofstream(base / "root" / "sub" / "a.fits") << "x";
    std::ofstream(base / "outside" / "b.fits") << "x";
    fs::create_symlink(base / "outside" / "b.fits", base / "root" / "link.fits");
  }
  void TearDown() override { fs::remove_all(base); }
  fs::path base;
};

TEST_F(PathPolicyTest, AcceptsFilesBelowARootOnly) {
  const PathPolicy p({base / "root"});
  EXPECT_EQ(p.input((base / "root/sub/a.fits").string()), fs::canonical(base / "root/sub/a.fits"));
  EXPECT_EQ(code_of([&] { p.input((base / "outside/b.fits").string()); }), ErrorCode::kPermissionDenied);
  EXPECT_EQ(code_of([&] { p.input((base / "root/../outside/b.fits").string()); }), ErrorCode::kPermissionDenied);
  EXPECT_EQ(code_of([&] { p.input((base / "root/link.fits").string()); }), ErrorCode::kPermissionDenied);
  EXPECT_EQ(code_of([&] { p.input((base / "root/missing.fits").string()); }), ErrorCode::kNotFound);
  EXPECT_EQ(code_of([&] { p.input((base / "outside/missing.fits").string()); }), ErrorCode::kPermissionDenied);
  EXPECT_EQ(code_of([&] { p.input("relative.fits"); }), ErrorCode::kPermissionDenied);
  EXPECT_EQ(code_of([&] { p.input((base / "root/sub").string()); }), ErrorCode::kInvalidArgument);
}

TEST_F(PathPolicyTest, OutputsNeedAnExistingDirectoryBelowARoot) {
  const PathPolicy p({base / "root"});
  EXPECT_EQ(p.output((base / "root/sub/new.fits").string()), fs::canonical(base / "root/sub") / "new.fits");
  EXPECT_EQ(code_of([&] { p.output((base / "outside/new.fits").string()); }), ErrorCode::kPermissionDenied);
  EXPECT_EQ(code_of([&] { p.output((base / "root/nodir/new.fits").string()); }), ErrorCode::kNotFound);
  EXPECT_EQ(code_of([&] { p.output((base / "root/link.fits").string()); }), ErrorCode::kPermissionDenied);
}

TEST_F(PathPolicyTest, NoRootsRefusesEverythingAndBadRootsAreErrors) {
  const PathPolicy none;
  EXPECT_FALSE(none.enabled());
  EXPECT_EQ(code_of([&] { none.input((base / "root/sub/a.fits").string()); }), ErrorCode::kPermissionDenied);
  EXPECT_EQ(code_of([&] { PathPolicy({base / "nope"}); }), ErrorCode::kInvalidArgument);
}

TEST(Admission, QueueBoundIsResourceExhausted) {
  Admission a(1, 1, 2);
  auto first = a.acquire({});
  EXPECT_EQ(first.threads(), 2);
  std::stop_source waiter_stop;
  auto waiter = std::async(std::launch::async, [&] { return code_of([&] { a.acquire(waiter_stop.get_token()); }); });
  while (a.queued() == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  EXPECT_EQ(code_of([&] { a.acquire({}); }), ErrorCode::kResourceExhausted);
  waiter_stop.request_stop();
  EXPECT_EQ(waiter.get(), ErrorCode::kCancelled);
  EXPECT_EQ(a.queued(), 0);
}

TEST(Admission, WaiterGetsTheSlotWhenReleasedAndSharesCpus) {
  Admission a(2, 4, 4);
  auto s1 = a.acquire({});
  auto s2 = a.acquire({});
  EXPECT_EQ(s1.threads(), 4);
  EXPECT_EQ(s2.threads(), 2);
  auto waiter = std::async(std::launch::async, [&] { return a.acquire({}).threads(); });
  while (a.queued() == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  s1 = Admission::Slot();
  EXPECT_EQ(waiter.get(), 2);
  EXPECT_EQ(a.running(), 1);
}

TEST(Admission, DeadlineAndDrain) {
  Admission a(1, 4, 1);
  auto s = a.acquire({});
  const auto soon = Admission::Clock::now() + std::chrono::milliseconds(30);
  EXPECT_EQ(code_of([&] { a.acquire({}, soon); }), ErrorCode::kDeadlineExceeded);
  EXPECT_EQ(code_of([&] { a.acquire({}, Admission::Clock::now() - std::chrono::seconds(1)); }),
            ErrorCode::kDeadlineExceeded);
  auto waiter = std::async(std::launch::async, [&] { return code_of([&] { a.acquire({}); }); });
  while (a.queued() == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  a.begin_drain();
  EXPECT_EQ(waiter.get(), ErrorCode::kUnavailable);
  EXPECT_EQ(code_of([&] { a.acquire({}); }), ErrorCode::kUnavailable);
}

TEST(CallStop, ServerShutdownTripsTheTokenWithItsReason) {
  std::stop_source server;
  CallStop stop(nullptr, server.get_token());
  EXPECT_FALSE(stop.stopped());
  EXPECT_FALSE(stop.stop_error().has_value());
  server.request_stop();
  EXPECT_TRUE(stop.token().stop_requested());
  EXPECT_EQ(stop.reason(), CallStop::Reason::kServerShutdown);
  EXPECT_EQ(stop.stop_error()->code(), ErrorCode::kUnavailable);
  stop.write_failed();  // the first reason stays
  EXPECT_EQ(stop.reason(), CallStop::Reason::kServerShutdown);
}

TEST(CallStop, WriteFailureIsCancelled) {
  CallStop stop(nullptr, {});
  stop.write_failed();
  EXPECT_TRUE(stop.stopped());
  EXPECT_EQ(stop.stop_error()->code(), ErrorCode::kCancelled);
}

// A handler's catch block: core errors keep their code, the stop reason wins, anything else is INTERNAL.
TEST(CallStop, StatusOfTheCurrentException) {
  auto status_of = [](const CallStop& stop, auto&& thrower) {
    try {
      thrower();
    } catch (...) {
      return status_of_current_exception(nullptr, stop, "Fit x", "Fit");
    }
    return grpc::Status::OK;
  };
  CallStop running(nullptr, {});
  const grpc::Status nf = status_of(running, [] { throw core::Error(ErrorCode::kNotFound, "no such file"); });
  EXPECT_EQ(nf.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(nf.error_message(), "no such file");
  const grpc::Status internal = status_of(running, [] { throw std::runtime_error("boom"); });
  EXPECT_EQ(internal.error_code(), grpc::StatusCode::INTERNAL);
  EXPECT_EQ(internal.error_message(), "Fit: boom");
  CallStop stopped(nullptr, {});
  stopped.cancel();
  const grpc::Status why = status_of(stopped, [] { throw core::Error(ErrorCode::kCancelled, "core cancelled"); });
  EXPECT_EQ(why.error_code(), grpc::StatusCode::CANCELLED);
  EXPECT_NE(why.error_message(), "core cancelled");
}

}  // namespace
}  // namespace anacal::server
