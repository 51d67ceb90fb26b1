// The CLI's shared remote layer: target resolution, the gRPC code -> exit code table, tokens.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>
#include <fstream>

#include "exit_codes.h"
#include "remote/remote.h"

namespace anacal::cli::remote {
namespace {

struct EnvGuard {
  explicit EnvGuard(const char* name) : name_(name) {
    if (const char* v = std::getenv(name)) old_ = v, had_ = true;
    unsetenv(name);
  }
  ~EnvGuard() {
    if (had_) setenv(name_, old_.c_str(), 1);
    else unsetenv(name_);
  }
  const char* name_;
  std::string old_;
  bool had_ = false;
};

TEST(RemoteTarget, FlagThenEnvironmentThenDefault) {
  EnvGuard env("ANACAL_SERVER");
  RemoteOptions o;
  EXPECT_EQ(target(o).uri, "127.0.0.1:50051");
  setenv("ANACAL_SERVER", "10.1.2.3:7000", 1);
  EXPECT_EQ(target(o).uri, "10.1.2.3:7000");
  o.server = "unix:/run/anacald.sock";
  EXPECT_EQ(target(o).uri, "unix:/run/anacald.sock");
  EXPECT_FALSE(target(o).round_robin);
}

TEST(RemoteTarget, AddressListsAreRoundRobin) {
  EnvGuard env("ANACAL_SERVER");
  RemoteOptions o;
  o.server = "10.0.0.1:50051,10.0.0.2:50051";
  const Target t = target(o);
  EXPECT_EQ(t.uri, "ipv4:10.0.0.1:50051,10.0.0.2:50051");
  EXPECT_TRUE(t.round_robin);
  EXPECT_EQ(t.display, o.server);
  o.server = "dns:///anacald.default.svc:50051";
  EXPECT_TRUE(target(o).round_robin);
  o.server = "host-a:1,host-b:2";
  EXPECT_THROW(target(o), core::Error);
}

TEST(RemoteExitCodes, FollowTheDocumentedTable) {
  using grpc::StatusCode;
  EXPECT_EQ(exit_code_for_grpc(StatusCode::OK), 0);
  EXPECT_EQ(exit_code_for_grpc(StatusCode::CANCELLED), 130);
  for (auto c : {StatusCode::INVALID_ARGUMENT, StatusCode::NOT_FOUND, StatusCode::PERMISSION_DENIED,
                 StatusCode::FAILED_PRECONDITION, StatusCode::DATA_LOSS, StatusCode::OUT_OF_RANGE})
    EXPECT_EQ(exit_code_for_grpc(c), 3) << grpc_code_name(c);
  EXPECT_EQ(exit_code_for_grpc(StatusCode::UNAVAILABLE), 4);
  EXPECT_EQ(exit_code_for_grpc(StatusCode::UNAUTHENTICATED), 4);
  EXPECT_EQ(exit_code_for_grpc(StatusCode::RESOURCE_EXHAUSTED), 5);
  EXPECT_EQ(exit_code_for_grpc(StatusCode::ALREADY_EXISTS), 2);
  for (auto c : {StatusCode::DEADLINE_EXCEEDED, StatusCode::UNIMPLEMENTED, StatusCode::INTERNAL, StatusCode::UNKNOWN})
    EXPECT_EQ(exit_code_for_grpc(c), 1) << grpc_code_name(c);
}

// Protects: the one client table has a row for every gRPC status code, and the exit code is the
// core code's (gRPC code -> ErrorCode -> exit code), so the two can never disagree again.
TEST(RemoteExitCodes, TheTableMapsEveryGrpcCodeThroughItsCoreCode) {
  for (int c = grpc::StatusCode::OK; c <= grpc::StatusCode::UNAUTHENTICATED; ++c) {
    const auto code = static_cast<grpc::StatusCode>(c);
    EXPECT_TRUE(grpc_code_known(code)) << c;
    EXPECT_EQ(std::string(grpc_code_name(code)) == "UNKNOWN", code == grpc::StatusCode::UNKNOWN) << c;
    EXPECT_EQ(exit_code_for_grpc(code), exit_code_for(error_code_for_grpc(code))) << grpc_code_name(code);
    EXPECT_EQ(RemoteError(code, "x").exit_code(), exit_code_for(RemoteError(code, "x").code())) << grpc_code_name(code);
  }
  EXPECT_EQ(error_code_for_grpc(grpc::StatusCode::OK), core::ErrorCode::kOk);
  EXPECT_EQ(error_code_for_grpc(grpc::StatusCode::UNAUTHENTICATED), core::ErrorCode::kUnavailable);
  EXPECT_EQ(error_code_for_grpc(grpc::StatusCode::OUT_OF_RANGE), core::ErrorCode::kInvalidArgument);
  // A code from a newer gRPC (or a corrupt job record) reads as UNKNOWN: failed, exit 1.
  const auto unheard_of = static_cast<grpc::StatusCode>(99);
  EXPECT_FALSE(grpc_code_known(unheard_of));
  EXPECT_STREQ(grpc_code_name(unheard_of), "UNKNOWN");
  EXPECT_EQ(exit_code_for_grpc(unheard_of), kExitFailed);
}

TEST(RemoteCheck, ThrowsARemoteErrorNamingCallServerAndCode) {
  EnvGuard env("ANACAL_SERVER");
  RemoteOptions o;
  o.server = "127.0.0.1:9";
  EXPECT_NO_THROW(check(grpc::Status::OK, "X", o));
  try {
    check(grpc::Status(grpc::StatusCode::PERMISSION_DENIED, "outside the roots"), "MeasureImage a.fits", o);
    FAIL() << "no throw";
  } catch (const RemoteError& e) {
    EXPECT_EQ(e.exit_code(), 3);
    EXPECT_EQ(e.code(), core::ErrorCode::kPermissionDenied);
    const std::string what = e.what();
    EXPECT_NE(what.find("MeasureImage a.fits on 127.0.0.1:9"), std::string::npos) << what;
    EXPECT_NE(what.find("PERMISSION_DENIED: outside the roots"), std::string::npos) << what;
  }
}

TEST(RemoteToken, FirstNonEmptyLineTrimmed) {
  EnvGuard env("ANACAL_TOKEN_FILE");
  const auto p = std::filesystem::temp_directory_path() / ("anacal-token-" + std::to_string(::getpid()));
  std::ofstream(p) << "\n   s3cret-token  \r\nsecond\n";
  RemoteOptions o;
  EXPECT_EQ(read_token(o), "");
  o.token_file = p.string();
  EXPECT_EQ(read_token(o), "s3cret-token");
  o.token_file = (p.string() + ".missing");
  EXPECT_THROW(read_token(o), core::Error);
  std::filesystem::remove(p);
}

}  // namespace
}  // namespace anacal::cli::remote
