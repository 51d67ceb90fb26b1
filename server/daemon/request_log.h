#pragma once
// A server interceptor for every call (ClickHouse's "request id on every call"): takes the
// client's `x-request-id` metadata or makes one, echoes it in the response metadata, logs one
// line per finished call (method, peer, status, duration), counts the calls served (health
// probes excluded) and the calls in flight (the drain waits for those). With `bearer_tokens`
// (the token processor has verified the call's `authorization`), the token's metadata is
// replaced by the client's identity (client_identity.h), so handlers never see the token; any
// client-sent identity metadata is dropped either way.
#include <atomic>
#include <cstdint>
#include <memory>

#include <grpcpp/support/server_interceptor.h>
#include <spdlog/logger.h>

namespace anacal::server {

inline constexpr const char* kRequestIdMetadata = "x-request-id";

std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface> make_request_log_interceptor(
    std::shared_ptr<spdlog::logger> logger, std::shared_ptr<std::atomic<std::int64_t>> served,
    std::shared_ptr<std::atomic<int>> in_flight, bool bearer_tokens = false);

}  // namespace anacal::server
