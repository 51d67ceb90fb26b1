#include "status_mapping.h"

#include <gtest/gtest.h>

namespace anacal::server {
namespace {

using core::ErrorCode;

TEST(StatusMapping, EveryCoreCodeHasItsGrpcCode) {
  EXPECT_EQ(to_grpc_code(ErrorCode::kOk), grpc::StatusCode::OK);
  EXPECT_EQ(to_grpc_code(ErrorCode::kInvalidArgument), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(to_grpc_code(ErrorCode::kNotFound), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(to_grpc_code(ErrorCode::kAlreadyExists), grpc::StatusCode::ALREADY_EXISTS);
  EXPECT_EQ(to_grpc_code(ErrorCode::kPermissionDenied), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_EQ(to_grpc_code(ErrorCode::kFailedPrecondition), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_EQ(to_grpc_code(ErrorCode::kResourceExhausted), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(to_grpc_code(ErrorCode::kDataLoss), grpc::StatusCode::DATA_LOSS);
  EXPECT_EQ(to_grpc_code(ErrorCode::kCancelled), grpc::StatusCode::CANCELLED);
  EXPECT_EQ(to_grpc_code(ErrorCode::kDeadlineExceeded), grpc::StatusCode::DEADLINE_EXCEEDED);
  EXPECT_EQ(to_grpc_code(ErrorCode::kUnimplemented), grpc::StatusCode::UNIMPLEMENTED);
  EXPECT_EQ(to_grpc_code(ErrorCode::kUnavailable), grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(to_grpc_code(ErrorCode::kInternal), grpc::StatusCode::INTERNAL);
}

TEST(StatusMapping, LongMessagesAreCappedAtOneKibibyte) {
  const core::Status status{ErrorCode::kInternal, std::string(5000, 'x')};
  const grpc::Status s = to_grpc_status(status);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INTERNAL);
  EXPECT_EQ(s.error_message().size(), kMaxStatusMessageBytes);
  EXPECT_EQ(s.error_message().substr(s.error_message().size() - 3), "...");
}

TEST(StatusMapping, ErrorKeepsItsMessage) {
  const grpc::Status s = to_grpc_status(core::Error(ErrorCode::kNotFound, "img.fits: no such file"));
  EXPECT_EQ(s.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(s.error_message(), "img.fits: no such file");
}

}  // namespace
}  // namespace anacal::server
