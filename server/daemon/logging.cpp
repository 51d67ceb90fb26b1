#include "logging.h"

#include <grpc/support/log.h>
#include <spdlog/pattern_formatter.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <nlohmann/json.hpp>

#include <cstdio>
#include <mutex>

namespace anacal::server {
namespace {

// gRPC calls the log function from its own threads, possibly before and after our logger lives.
std::mutex grpc_log_mutex;
std::shared_ptr<spdlog::logger> grpc_log_target;

void grpc_log(gpr_log_func_args* args) {
  std::shared_ptr<spdlog::logger> target;
  {
    std::lock_guard lock(grpc_log_mutex);
    target = grpc_log_target;
  }
  const char* file = args->file ? args->file : "?";
  if (!target) {
    std::fprintf(stderr, "grpc %s:%d %s\n", file, args->line, args->message);
    return;
  }
  const auto level = args->severity == GPR_LOG_SEVERITY_ERROR  ? spdlog::level::err
                     : args->severity == GPR_LOG_SEVERITY_INFO ? spdlog::level::info
                                                               : spdlog::level::debug;
  target->log(level, "grpc {}:{}: {}", file, args->line, args->message);
}

// %* in the JSON pattern: the message as a JSON string, so that quotes and newlines in messages
// never break a line of the log.
class JsonMessageFlag final : public spdlog::custom_flag_formatter {
 public:
  void format(const spdlog::details::log_msg& msg, const std::tm&, spdlog::memory_buf_t& dest) override {
    const std::string quoted = json_quote(std::string(msg.payload.data(), msg.payload.size()));
    dest.append(quoted.data(), quoted.data() + quoted.size());
  }
  std::unique_ptr<custom_flag_formatter> clone() const override { return std::make_unique<JsonMessageFlag>(); }
};

}  // namespace

std::string json_quote(const std::string& text) {
  // nlohmann's encoder escapes '"', '\\' and U+0000..U+001F and, with `replace`, writes U+FFFD for
  // each byte that is not part of valid UTF-8 (file names and FITS header bytes in messages).
  std::string out = nlohmann::json(text).dump(-1, ' ', /*ensure_ascii=*/false, nlohmann::json::error_handler_t::replace);
  // DEL and the C1 controls (U+0080..U+009F, UTF-8 C2 80..C2 9F) are valid JSON but move
  // terminals; escape them too.
  std::string escaped;
  escaped.reserve(out.size());
  for (std::size_t i = 0; i < out.size(); ++i) {
    const auto c = static_cast<unsigned char>(out[i]);
    const auto next = i + 1 < out.size() ? static_cast<unsigned char>(out[i + 1]) : 0;
    char buf[8];
    if (c == 0x7f) {
      escaped += "\\u007f";
    } else if (c == 0xc2 && next >= 0x80 && next <= 0x9f) {
      std::snprintf(buf, sizeof buf, "\\u%04x", next);
      escaped += buf;
      ++i;
    } else {
      escaped += static_cast<char>(c);
    }
  }
  return escaped;
}

void release_grpc_log() {
  std::lock_guard lock(grpc_log_mutex);
  grpc_log_target.reset();
}

std::shared_ptr<spdlog::logger> make_daemon_logger(const std::string& format, const std::string& level) {
  auto sink = std::make_shared<spdlog::sinks::stderr_sink_mt>();
  auto logger = std::make_shared<spdlog::logger>("anacald", sink);
  auto formatter = std::make_unique<spdlog::pattern_formatter>(spdlog::pattern_time_type::utc);
  if (format == "json") {
    formatter->add_flag<JsonMessageFlag>('*').set_pattern(
        R"({"time":"%Y-%m-%dT%H:%M:%S.%eZ","level":"%l","logger":"%n","pid":%P,"thread":%t,"msg":%*})");
  } else {
    formatter->set_pattern("%Y-%m-%dT%H:%M:%S.%eZ %^%-5l%$ [%n] %v");
  }
  logger->set_formatter(std::move(formatter));
  logger->set_level(spdlog::level::from_str(level));
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(logger);
  {
    std::lock_guard lock(grpc_log_mutex);
    grpc_log_target = logger;
  }
  gpr_set_log_function(grpc_log);
  // gRPC's INFO lines are about its internals; users see them only with --log-level debug.
  gpr_set_log_verbosity(level == "debug" ? GPR_LOG_SEVERITY_DEBUG : GPR_LOG_SEVERITY_ERROR);
  return logger;
}

}  // namespace anacal::server
