#include "request_log.h"

#include <grpcpp/server_context.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>

#include "client_identity.h"

namespace anacal::server {
namespace {

using grpc::experimental::InterceptionHookPoints;

std::string new_request_id() {
  static std::atomic<std::uint64_t> counter{0};
  char buf[40];
  std::snprintf(buf, sizeof buf, "%x-%llx", static_cast<unsigned>(::getpid()),
                static_cast<unsigned long long>(++counter));
  return buf;
}

std::string clean(std::string id) {
  if (id.size() > 128) id.resize(128);  // a client's id goes into every log line: keep it sane
  for (char& c : id)
    if (c < 0x21 || c > 0x7e) c = '_';
  return id;
}

class RequestLog final : public grpc::experimental::Interceptor {
 public:
  RequestLog(grpc::experimental::ServerRpcInfo* info, std::shared_ptr<spdlog::logger> logger,
             std::shared_ptr<std::atomic<std::int64_t>> served, std::shared_ptr<std::atomic<int>> in_flight,
             bool bearer_tokens)
      : info_(info), logger_(std::move(logger)), served_(std::move(served)), in_flight_(std::move(in_flight)),
        bearer_tokens_(bearer_tokens), start_(std::chrono::steady_clock::now()) {
    if (in_flight_) in_flight_->fetch_add(1);
  }
  ~RequestLog() override {
    if (in_flight_) in_flight_->fetch_sub(1);
  }

  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(InterceptionHookPoints::POST_RECV_INITIAL_METADATA)) {
      if (auto* md = methods->GetRecvInitialMetadata()) {
        const auto it = md->find(kRequestIdMetadata);
        if (it != md->end()) request_id_ = clean(std::string(it->second.data(), it->second.size()));
        set_client_identity(*md);
      }
      if (request_id_.empty()) request_id_ = new_request_id();
    }
    if (methods->QueryInterceptionHookPoint(InterceptionHookPoints::PRE_SEND_INITIAL_METADATA)) {
      if (auto* md = methods->GetSendInitialMetadata(); md && !request_id_.empty()) md->insert({kRequestIdMetadata, request_id_});
    }
    if (methods->QueryInterceptionHookPoint(InterceptionHookPoints::PRE_SEND_STATUS)) {
      const grpc::Status status = methods->GetSendStatus();
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count();
      const std::string method = info_->method() ? info_->method() : "?";
      // Health probes arrive every few seconds: keep them out of the info log.
      const bool probe = method.rfind("/grpc.health.v1.Health/", 0) == 0;
      const auto level = !status.ok() ? spdlog::level::warn : probe ? spdlog::level::debug : spdlog::level::info;
      if (logger_ && logger_->should_log(level)) {
        std::string peer = info_->server_context() ? info_->server_context()->peer() : "";
        logger_->log(level, "rpc {} request_id={} peer={} status={}{}{} {:.1f} ms", method, request_id_, peer,
                     static_cast<int>(status.error_code()), status.ok() ? "" : " message=",
                     status.ok() ? "" : status.error_message(), ms);
      }
      if (served_ && !probe) served_->fetch_add(1);
    }
    methods->Proceed();
  }

 private:
  // The metadata map is the ServerContext's client_metadata(): what the handlers read.
  void set_client_identity(std::multimap<grpc::string_ref, grpc::string_ref>& md) {
    md.erase(kClientIdMetadata);  // a client does not choose its own identity
    const auto token = md.find("authorization");
    if (!bearer_tokens_ || token == md.end()) return;
    static const std::string prefix = "Bearer ";
    const std::string_view value(token->second.data(), token->second.size());
    client_id_ = token_identity(value.substr(std::min(prefix.size(), value.size())));
    md.erase("authorization");
    md.insert({kClientIdMetadata, client_id_});  // points into client_id_, which outlives the handler
  }

  grpc::experimental::ServerRpcInfo* info_;
  std::shared_ptr<spdlog::logger> logger_;
  std::shared_ptr<std::atomic<std::int64_t>> served_;
  std::shared_ptr<std::atomic<int>> in_flight_;
  const bool bearer_tokens_;
  std::chrono::steady_clock::time_point start_;
  std::string request_id_;
  std::string client_id_;
};

class RequestLogFactory final : public grpc::experimental::ServerInterceptorFactoryInterface {
 public:
  RequestLogFactory(std::shared_ptr<spdlog::logger> logger, std::shared_ptr<std::atomic<std::int64_t>> served,
                    std::shared_ptr<std::atomic<int>> in_flight, bool bearer_tokens)
      : logger_(std::move(logger)), served_(std::move(served)), in_flight_(std::move(in_flight)),
        bearer_tokens_(bearer_tokens) {}
  grpc::experimental::Interceptor* CreateServerInterceptor(grpc::experimental::ServerRpcInfo* info) override {
    return new RequestLog(info, logger_, served_, in_flight_, bearer_tokens_);
  }

 private:
  std::shared_ptr<spdlog::logger> logger_;
  std::shared_ptr<std::atomic<std::int64_t>> served_;
  std::shared_ptr<std::atomic<int>> in_flight_;
  const bool bearer_tokens_;
};

}  // namespace

std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface> make_request_log_interceptor(
    std::shared_ptr<spdlog::logger> logger, std::shared_ptr<std::atomic<std::int64_t>> served,
    std::shared_ptr<std::atomic<int>> in_flight, bool bearer_tokens) {
  return std::make_unique<RequestLogFactory>(std::move(logger), std::move(served), std::move(in_flight), bearer_tokens);
}

}  // namespace anacal::server
