#include "client_identity.h"

#include "anacal/core/sha256.h"

namespace anacal::server {

std::string peer_host(const std::string& peer) {
  if (peer.empty()) return "unknown";
  const bool v4 = peer.rfind("ipv4:", 0) == 0, v6 = peer.rfind("ipv6:", 0) == 0;
  if (!v4 && !v6) return peer;
  const auto colon = peer.rfind(':');
  if (colon <= 5) return peer;
  // gRPC writes the address as a URI: "ipv6:[::1]:port" or, percent-encoded, "ipv6:%5B::1%5D:port".
  if (v6 && peer[colon - 1] != ']' && !peer.substr(0, colon).ends_with("%5D")) return peer;
  return peer.substr(0, colon);
}

std::string token_identity(std::string_view bearer_token) {
  return "token:" + core::sha256_hex(bearer_token).substr(0, 16);
}

std::string client_identity(const grpc::ServerContext& context) {
  const auto& md = context.client_metadata();
  if (const auto it = md.find(kClientIdMetadata); it != md.end()) return std::string(it->second.data(), it->second.size());
  return peer_host(context.peer());
}

}  // namespace anacal::server
