// The bearer-token processor and the token file rules.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>

#include "anacal/core/error.h"
#include "anacal/core/sha256.h"
#include "auth.h"

namespace anacal::server {
namespace {

namespace fs = std::filesystem;

fs::path token_file(const std::string& text, mode_t mode) {
  const fs::path dir = fs::temp_directory_path() / ("anacald_auth_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  static int n = 0;
  const fs::path p = dir / ("tokens" + std::to_string(n++));
  std::ofstream(p) << text;
  ::chmod(p.c_str(), mode);
  return p;
}

grpc::Status check(BearerTokenProcessor& p, const std::vector<std::pair<std::string, std::string>>& md,
                   grpc::AuthMetadataProcessor::OutputMetadata* consumed = nullptr) {
  grpc::AuthMetadataProcessor::InputMetadata in;
  for (const auto& [k, v] : md) in.insert({grpc::string_ref(k), grpc::string_ref(v)});
  grpc::AuthMetadataProcessor::OutputMetadata c, response;
  return p.Process(in, nullptr, consumed ? consumed : &c, &response);
}

TEST(TokenFile, ReadsHashesAndRefusesOpenModes) {
  const std::string h = core::sha256_hex("s3cret");
  const auto good = token_file("# tokens\n\n" + h + "\n" + core::sha256_hex("other") + "\n", 0600);
  const auto hashes = load_token_hashes(good.string());
  EXPECT_EQ(hashes.size(), 2u);
  EXPECT_TRUE(hashes.count(h));

  const auto open = token_file(h + "\n", 0644);
  try {
    load_token_hashes(open.string());
    FAIL() << "a world-readable token file was accepted";
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kPermissionDenied);
    EXPECT_NE(std::string(e.what()).find("chmod 600"), std::string::npos) << e.what();
  }
  EXPECT_THROW(load_token_hashes(token_file(h + "\n", 0640).string()), core::Error);

  // A raw token instead of its hash is refused, naming the line.
  try {
    load_token_hashes(token_file(h + "\nplain-token\n", 0600).string());
    FAIL();
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find(":2:"), std::string::npos) << e.what();
  }
  EXPECT_THROW(load_token_hashes("/nonexistent/tokens"), core::Error);
  EXPECT_THROW(load_token_hashes(token_file("# none\n", 0600).string()), core::Error);
}

TEST(BearerTokenProcessor, RightWrongAndMissingToken) {
  BearerTokenProcessor p({core::sha256_hex("s3cret")});
  EXPECT_FALSE(p.IsBlocking());
  grpc::AuthMetadataProcessor::OutputMetadata consumed;
  EXPECT_TRUE(check(p, {{"authorization", "Bearer s3cret"}}, &consumed).ok());
  // Left to the request-log interceptor, which replaces it by the client's identity before any
  // handler runs (request_log_test.cpp), so handlers still never see the token.
  EXPECT_EQ(consumed.count("authorization"), 0u);
  EXPECT_EQ(check(p, {{"authorization", "Bearer wrong"}}).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(check(p, {{"authorization", "s3cret"}}).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(check(p, {{"authorization", "Bearer "}}).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(check(p, {}).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(check(p, {{":path", "/anacal.v1.InfoService/GetServerInfo"}}).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  // Health probes need no token.
  EXPECT_TRUE(check(p, {{":path", "/grpc.health.v1.Health/Check"}}).ok());
}

}  // namespace
}  // namespace anacal::server
