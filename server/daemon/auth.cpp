#include "auth.h"

#include <sys/stat.h>

#include <cctype>
#include <fstream>
#include <sstream>

#include "anacal/core/error.h"
#include "anacal/core/sha256.h"

namespace anacal::server {
namespace {
using core::ErrorCode;

std::string read_file(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) core::fail(ErrorCode::kNotFound, std::string(what) + " " + path + ": cannot be read");
  std::ostringstream s;
  s << in.rdbuf();
  if (s.str().empty()) core::fail(ErrorCode::kInvalidArgument, std::string(what) + " " + path + ": empty file");
  return s.str();
}

// Compares all bytes whatever the first difference, so timing does not reveal a prefix.
bool same(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

}  // namespace

std::set<std::string> load_token_hashes(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) core::fail(ErrorCode::kNotFound, "token_file " + path + ": no such file");
  if (st.st_mode & (S_IRWXG | S_IRWXO)) {
    std::ostringstream mode;
    mode << std::oct << (st.st_mode & 0777);
    core::fail(ErrorCode::kPermissionDenied, "token_file " + path + ": mode 0" + mode.str() +
                                                 " lets group/others access it; run chmod 600 " + path);
  }
  std::ifstream in(path);
  if (!in) core::fail(ErrorCode::kPermissionDenied, "token_file " + path + ": cannot be read");
  std::set<std::string> hashes;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const auto b = line.find_first_not_of(" \t\r");
    if (b == std::string::npos || line[b] == '#') continue;
    std::string h = line.substr(b, line.find_last_not_of(" \t\r") - b + 1);
    bool hex = h.size() == 64;
    for (char& c : h) {
      c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      hex = hex && std::isxdigit(static_cast<unsigned char>(c));
    }
    if (!hex)
      core::fail(ErrorCode::kInvalidArgument, "token_file " + path + ":" + std::to_string(number) +
                                                  ": expected the 64 hex digits of a token's SHA-256 "
                                                  "(e.g. printf %s TOKEN | sha256sum), not a token");
    hashes.insert(h);
  }
  if (hashes.empty()) core::fail(ErrorCode::kInvalidArgument, "token_file " + path + ": holds no token hashes");
  return hashes;
}

BearerTokenProcessor::BearerTokenProcessor(std::set<std::string> token_sha256_hex) : hashes_(std::move(token_sha256_hex)) {}

grpc::Status BearerTokenProcessor::Process(const InputMetadata& auth_metadata, grpc::AuthContext*,
                                           OutputMetadata* consumed_auth_metadata, OutputMetadata*) {
  // Health checks stay open: probes (kubelet, anacal-cli health) carry no token.
  const auto path = auth_metadata.find(":path");
  if (path != auth_metadata.end() && path->second.starts_with("/grpc.health.v1.Health/")) return grpc::Status::OK;
  const auto header = auth_metadata.find("authorization");
  if (header == auth_metadata.end())
    return {grpc::StatusCode::UNAUTHENTICATED, "missing 'authorization: Bearer <token>' metadata"};
  const std::string value(header->second.data(), header->second.size());
  static const std::string prefix = "Bearer ";
  if (value.size() <= prefix.size() || value.compare(0, prefix.size(), prefix) != 0)
    return {grpc::StatusCode::UNAUTHENTICATED, "the authorization metadata must be 'Bearer <token>'"};
  const std::string digest = core::sha256_hex(std::string_view(value).substr(prefix.size()));
  bool known = false;
  for (const auto& h : hashes_) known = same(h, digest) || known;
  if (!known) return {grpc::StatusCode::UNAUTHENTICATED, "unknown bearer token"};
  // Not consumed here: the request-log interceptor replaces it by the client's identity (a digest
  // prefix) before any handler runs. (An AuthContext property would not do: gRPC shares the
  // AuthContext among the calls of one connection, so it would name another call's token.)
  (void)consumed_auth_metadata;
  return grpc::Status::OK;
}

std::shared_ptr<grpc::ServerCredentials> make_tls_credentials(const TlsFiles& files,
                                                              std::shared_ptr<grpc::AuthMetadataProcessor> processor) {
  grpc::SslServerCredentialsOptions options(files.client_ca.empty()
                                                ? GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE
                                                : GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY);
  options.pem_key_cert_pairs.push_back({read_file(files.key, "tls_key"), read_file(files.cert, "tls_cert")});
  if (!files.client_ca.empty()) options.pem_root_certs = read_file(files.client_ca, "tls_client_ca");
  auto credentials = grpc::SslServerCredentials(options);
  if (!credentials) core::fail(ErrorCode::kInvalidArgument, "tls_cert/tls_key: gRPC refused the TLS credentials");
  if (processor) credentials->SetAuthMetadataProcessor(std::move(processor));
  return credentials;
}

}  // namespace anacal::server
