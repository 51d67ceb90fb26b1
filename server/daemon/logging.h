#pragma once
// The daemon's one logger (docs/design/service.md §7): stderr, plain or JSON lines (UTC timestamps), and
// gRPC's own log routed into it through gpr_set_log_function.
#include <memory>
#include <string>

#include <spdlog/logger.h>

namespace anacal::server {

// format: "plain" | "json"; level: "debug" | "info" | "warn" | "error". Also registers the logger
// as spdlog's default and routes gRPC's log into it (gRPC verbosity follows `level`).
std::shared_ptr<spdlog::logger> make_daemon_logger(const std::string& format, const std::string& level);

// gRPC's log goes back to plain stderr (at exit, when the logger is about to go away).
void release_grpc_log();

// One JSON string literal (quotes included), for the JSON pattern and structured messages.
std::string json_quote(const std::string& text);

}  // namespace anacal::server
