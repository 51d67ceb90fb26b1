// server::status_of_current_exception(ExceptionPolicy): the one exception -> status policy of
// every handler (before: four, each with its own rules for bad_alloc, paths and logging).
#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <new>
#include <sstream>
#include <stdexcept>

#include "status_mapping.h"

namespace anacal::server {
namespace {

using core::ErrorCode;

template <class Thrower>
grpc::Status status_of(const ExceptionPolicy& policy, Thrower&& thrower) {
  try {
    thrower();
  } catch (...) {
    return status_of_current_exception(policy);
  }
  ADD_FAILURE() << "nothing was thrown";
  return grpc::Status::OK;
}

std::string spool_to_client(std::string text) {
  const std::string spool = "/srv/spool/0123abcd.fits";
  for (std::size_t at; (at = text.find(spool)) != std::string::npos;) text.replace(at, spool.size(), "field.fits");
  return text;
}

TEST(ExceptionPolicy, CoreErrorsKeepTheirCodeAndMessage) {
  for (const ErrorCode code : {ErrorCode::kInvalidArgument, ErrorCode::kNotFound, ErrorCode::kPermissionDenied,
                               ErrorCode::kResourceExhausted, ErrorCode::kDataLoss, ErrorCode::kCancelled,
                               ErrorCode::kUnavailable, ErrorCode::kInternal}) {
    const grpc::Status s = status_of({.call = "MeasureImage"}, [&] { throw core::Error(code, "img.fits: bad"); });
    EXPECT_EQ(s.error_code(), to_grpc_code(code));
    EXPECT_EQ(s.error_message(), "img.fits: bad");  // no call prefix on a core error's own text
  }
}

// Protects: spool paths never reach the client when scrubbing is on, and only then.
TEST(ExceptionPolicy, ScrubbingRewritesTheStatusMessageOnlyWhenAsked) {
  const auto thrower = [] { throw core::Error(ErrorCode::kInvalidArgument, "/srv/spool/0123abcd.fits: NAXIS 3"); };
  EXPECT_EQ(status_of({.call = "MeasureImage"}, thrower).error_message(), "/srv/spool/0123abcd.fits: NAXIS 3");
  EXPECT_EQ(status_of({.call = "MeasureImage", .scrub = spool_to_client}, thrower).error_message(), "field.fits: NAXIS 3");
  // Library exceptions name paths too (std::filesystem_error): scrubbed the same way.
  const grpc::Status fs_error = status_of({.call = "MeasureImage", .scrub = spool_to_client}, [] {
    throw std::filesystem::filesystem_error("rename", "/srv/spool/0123abcd.fits",
                                            std::make_error_code(std::errc::no_such_file_or_directory));
  });
  EXPECT_EQ(fs_error.error_code(), grpc::StatusCode::INTERNAL);
  EXPECT_EQ(fs_error.error_message().find("/srv/spool"), std::string::npos) << fs_error.error_message();
  EXPECT_NE(fs_error.error_message().find("field.fits"), std::string::npos) << fs_error.error_message();
}

TEST(ExceptionPolicy, BadAllocIsResourceExhaustedOnlyWhenAsked) {
  const auto thrower = [] { throw std::bad_alloc(); };
  const grpc::Status limit = status_of({.call = "MeasureImage", .bad_alloc_is_resource_exhausted = true}, thrower);
  EXPECT_EQ(limit.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(limit.error_message(), "MeasureImage: out of memory");
  const grpc::Status internal = status_of({.call = "Fit"}, thrower);
  EXPECT_EQ(internal.error_code(), grpc::StatusCode::INTERNAL);
  EXPECT_EQ(internal.error_message().rfind("Fit: ", 0), 0u) << internal.error_message();
}

TEST(ExceptionPolicy, OtherStandardExceptionsAreInternalNamingTheCall) {
  const grpc::Status s = status_of({.call = "GetServerInfo"}, [] { throw std::runtime_error("boom"); });
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INTERNAL);
  EXPECT_EQ(s.error_message(), "GetServerInfo: boom");
}

// Protects: an exception of no standard type is an INTERNAL status, not an escape from the
// handler (the former policies rethrew it out of their catch blocks).
TEST(ExceptionPolicy, ExceptionsOfUnknownTypeAreInternalWithAFixedText) {
  struct Opaque {
    const char* what() const { return "/srv/secret/path"; }
  };
  const grpc::Status s = status_of({.call = "SubmitJob"}, [] { throw Opaque{}; });
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INTERNAL);
  EXPECT_EQ(s.error_message(), "SubmitJob: an exception of unknown type");
  EXPECT_EQ(status_of({.call = "SubmitJob"}, [] { throw 42; }).error_message(), "SubmitJob: an exception of unknown type");
}

TEST(ExceptionPolicy, TheStopReasonWinsOverWhatTheStopMadeTheWorkThrow) {
  const ExceptionPolicy stopped{.call = "Fit", .stopped = core::Error(ErrorCode::kDeadlineExceeded, "the deadline passed")};
  for (const grpc::Status& s : {status_of(stopped, [] { throw core::Error(ErrorCode::kCancelled, "core cancelled"); }),
                                status_of(stopped, [] { throw std::runtime_error("broken pipe"); })}) {
    EXPECT_EQ(s.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
    EXPECT_EQ(s.error_message(), "the deadline passed");
  }
}

// The log keeps the full text (the operator's), the status the scrubbed one (the client's).
TEST(ExceptionPolicy, TheLogLineNamesTheCallWithTheUnscrubbedText) {
  std::ostringstream out;
  auto logger = std::make_shared<spdlog::logger>("policy-test", std::make_shared<spdlog::sinks::ostream_sink_st>(out));
  logger->set_pattern("%l %v");
  const ExceptionPolicy p{.call = "MeasureImage", .log_what = "[r1] MeasureImage", .logger = logger, .scrub = spool_to_client};
  status_of(p, [] { throw core::Error(ErrorCode::kInvalidArgument, "/srv/spool/0123abcd.fits: NAXIS 3"); });
  status_of(p, [] { throw std::runtime_error("boom"); });
  logger->flush();
  EXPECT_NE(out.str().find("warning [r1] MeasureImage failed: /srv/spool/0123abcd.fits: NAXIS 3"), std::string::npos)
      << out.str();
  EXPECT_NE(out.str().find("error [r1] MeasureImage: internal error: boom"), std::string::npos) << out.str();
}

}  // namespace
}  // namespace anacal::server
