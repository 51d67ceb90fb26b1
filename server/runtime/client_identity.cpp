#include "client_identity.h"

#include <grpcpp/security/auth_context.h>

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

std::string client_identity(const grpc::ServerContext& context) {
  if (const auto auth = context.auth_context()) {
    const auto ids = auth->FindPropertyValues(kTokenIdProperty);
    if (!ids.empty()) return "token:" + std::string(ids.front().data(), ids.front().size());
  }
  return peer_host(context.peer());
}

}  // namespace anacal::server
