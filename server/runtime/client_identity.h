#pragma once
// Who a call comes from, for per-client limits (the spool quota): the bearer token when the
// daemon checks tokens (every client of one token is one client), else the peer's address
// without its port (every connection from one host is one client).
#include <string>
#include <string_view>

#include <grpcpp/server_context.h>

namespace anacal::server {

// The call metadata that carries the identity of a token client to the handlers. The daemon's
// request-log interceptor sets it from the (already verified) `authorization` metadata, which it
// removes, and drops any value a client sent itself, before any handler runs.
inline constexpr char kClientIdMetadata[] = "x-anacal-client";

// "token:" + the first 16 hex digits of the token's SHA-256 (the token file's line starts with
// them; the token itself never appears).
std::string token_identity(std::string_view bearer_token);

// The kClientIdMetadata value if present, else peer_host(context.peer()).
std::string client_identity(const grpc::ServerContext& context);

// "ipv4:127.0.0.1:5123" -> "ipv4:127.0.0.1", "ipv6:[::1]:5123" -> "ipv6:[::1]" (also with the
// brackets percent-encoded, "ipv6:%5B::1%5D:5123" -> "ipv6:%5B::1%5D"); other forms
// (unix:..., inproc) unchanged; "" -> "unknown".
std::string peer_host(const std::string& peer);

}  // namespace anacal::server
