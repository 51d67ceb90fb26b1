#pragma once
// Remote access (docs/design/service.md §5): TLS server credentials (optionally mutual) and bearer tokens
// checked in one grpc::AuthMetadataProcessor, never in the handlers. Tokens are stored as hex
// SHA-256 digests, one per line, in a file that only its owner may read.
#include <memory>
#include <set>
#include <string>

#include <grpcpp/security/auth_metadata_processor.h>
#include <grpcpp/security/server_credentials.h>

namespace anacal::server {

// Hex SHA-256 lines ('#' comments and blank lines ignored). kPermissionDenied if the file is
// readable or writable by group or others, kNotFound if missing, kInvalidArgument for a line
// that is not 64 hex digits (the message names the line).
std::set<std::string> load_token_hashes(const std::string& path);

class BearerTokenProcessor final : public grpc::AuthMetadataProcessor {
 public:
  explicit BearerTokenProcessor(std::set<std::string> token_sha256_hex);
  bool IsBlocking() const override { return false; }  // a hash and a lookup: no I/O
  grpc::Status Process(const InputMetadata& auth_metadata, grpc::AuthContext* context,
                       OutputMetadata* consumed_auth_metadata, OutputMetadata* response_metadata) override;

 private:
  std::set<std::string> hashes_;
};

struct TlsFiles {
  std::string cert, key, client_ca;  // client_ca non-empty: clients must present a certificate it signed
};

// SslServerCredentials from PEM files (kNotFound / kInvalidArgument naming the file); with a
// non-null processor, tokens are checked on every call.
std::shared_ptr<grpc::ServerCredentials> make_tls_credentials(const TlsFiles& files,
                                                              std::shared_ptr<grpc::AuthMetadataProcessor> processor);

}  // namespace anacal::server
