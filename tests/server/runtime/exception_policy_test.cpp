// The CallStop form of status_of_current_exception (Validation, Simulation and Fit handlers).
#include <gtest/gtest.h>

#include <stdexcept>

#include "call_stop.h"

namespace anacal::server {
namespace {

// Protects: a handler's catch (...) that caught an exception of no standard type answers INTERNAL
// (before, status_of_current_exception rethrew it out of the handler: gRPC answered UNKNOWN, a
// job worker thread called std::terminate).
TEST(CallStopExceptionPolicy, AnExceptionOfUnknownTypeIsInternal) {
  CallStop running(nullptr, {});
  grpc::Status s;
  EXPECT_NO_THROW({
    try {
      throw 42;
    } catch (...) {
      s = status_of_current_exception(nullptr, running, "Fit x", "Fit");
    }
  });
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INTERNAL);
  EXPECT_EQ(s.error_message(), "Fit: an exception of unknown type");
}

}  // namespace
}  // namespace anacal::server

namespace anacal::server {
namespace {

// Protects: the stop reason explains any failure the stop caused, not only a core::Error (before,
// a library exception thrown by stopped work was reported as INTERNAL).
TEST(CallStopExceptionPolicy, TheStopReasonWinsOverALibraryException) {
  CallStop stopped(nullptr, {});
  stopped.cancel();
  grpc::Status s;
  try {
    throw std::runtime_error("broken pipe");
  } catch (...) {
    s = status_of_current_exception(nullptr, stopped, "Fit x", "Fit");
  }
  EXPECT_EQ(s.error_code(), grpc::StatusCode::CANCELLED);
  EXPECT_EQ(s.error_message(), "cancelled by the client");
}

}  // namespace
}  // namespace anacal::server
