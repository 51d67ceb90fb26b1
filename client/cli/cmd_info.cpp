// `anacal-cli info`: this client's version and the server's ServerInfo (GetServerInfo); with
// --local, product identity, library versions, CPUs and the effective local configuration.
#include <google/protobuf/stubs/common.h>
#include <google/protobuf/util/json_util.h>
#include <grpcpp/grpcpp.h>

#include <iostream>
#include <nlohmann/json.hpp>

#include "anacal/config/config_builder.h"
#include "anacal/core/threads.h"
#include "anacal/core/version.h"
#include "anacal/io/fits_image.h"
#include "anacal/v1/info.grpc.pb.h"
#include "commands.h"
#include "remote/remote.h"
#include "settings_options.h"

namespace anacal::cli {
namespace {

std::string protobuf_version() {
  const int v = GOOGLE_PROTOBUF_VERSION;  // e.g. 3021012
  return std::to_string(v / 1000000) + "." + std::to_string(v / 1000 % 1000) + "." + std::to_string(v % 1000);
}

struct InfoOptions {
  SettingsOptions settings;
  std::string format = "text";
  bool local = false;
};

std::string card_text(const v1::HeaderCard& c) { return c.value(); }

void run_info_remote(const InfoOptions& options, const GlobalOptions& global) {
  auto stub = v1::InfoService::NewStub(remote::make_channel(global.remote));
  v1::ServerInfo info;
  {
    remote::Call call(global.remote, std::chrono::seconds(15));
    remote::check(stub->GetServerInfo(&call.context(), v1::GetServerInfoRequest(), &info), "GetServerInfo", global.remote);
  }
  const std::string client = "anacal-cli " + core::product_version() + " (git " + core::git_revision() + ")";
  const std::string server = remote::target(global.remote).display;
  if (options.format == "json") {
    std::string json;
    google::protobuf::util::JsonPrintOptions po;
    po.preserve_proto_field_names = true;
    po.always_print_primitive_fields = true;
    (void)google::protobuf::util::MessageToJsonString(info, &json, po);
    nlohmann::ordered_json j;
    j["client"] = client;
    j["server_address"] = server;
    j["server"] = nlohmann::json::parse(json);
    std::cout << j.dump(2) << '\n';
    return;
  }
  const auto& b = info.build();
  const auto& l = info.limits();
  std::vector<std::pair<std::string, std::string>> rows = {
      {"client", client},
      {"server_address", server},
      {"api_version", info.api_version()},
      {"server_version", b.server_version() + " (git " + b.git_sha() + ")"},
      {"core_version", b.core_version()},
      {"server_grpc", b.grpc_version()},
      {"server_protobuf", b.protobuf_version()},
      {"server_fftw", b.fftw_version()},
      {"server_cfitsio", b.cfitsio_version()},
      {"instance", info.instance_id()},
      {"uptime_s", std::to_string(info.uptime_s())},
      {"threads", std::to_string(info.threads())},
      {"config_sha256", info.config_sha256()},
      {"settings_sha256", info.settings_sha256()},
      {"preset", info.estimator_preset()},
      {"psf", info.psf_description()},
      {"shear_convention", info.shear_convention_text()},
      {"max_pixels", std::to_string(l.max_pixels())},
      {"max_request_bytes", std::to_string(l.max_request_bytes())},
      {"max_upload_bytes", std::to_string(l.max_upload_bytes())},
      {"max_message_bytes", std::to_string(l.max_message_bytes())},
      {"chunk_bytes", std::to_string(l.chunk_bytes())},
      {"max_jobs", std::to_string(l.max_concurrent_jobs()) + " running, " + std::to_string(l.max_queued_jobs()) + " queued"},
  };
  std::string features, roots;
  for (const auto& f : info.features()) features += (features.empty() ? "" : " ") + f;
  for (const auto& r : info.allowed_roots()) roots += (roots.empty() ? "" : " ") + r;
  rows.emplace_back("features", features);
  rows.emplace_back("allowed_roots", roots.empty() ? "(none: server paths refused)" : roots);
  for (const auto& [key, value] : rows) std::cout << key << std::string(key.size() < 18 ? 18 - key.size() : 1, ' ') << value << '\n';
  if (!info.settings_yaml().empty()) std::cout << "\n# server estimator defaults\n" << info.settings_yaml();
  else
    for (const auto& c : info.estimator_settings()) std::cout << c.key() << ": " << card_text(c) << '\n';
}

void run_info(const InfoOptions& options) {
  const config::Settings settings = options.settings.build();
  const std::string sha = config::settings_sha256(settings);
  const std::vector<std::pair<std::string, std::string>> rows = {
      {"product", "anacald " + core::product_version()},
      {"git_revision", core::git_revision()},
      {"grpc", grpc::Version()},
      {"protobuf", protobuf_version()},
      {"fftw", core::fftw_library_version()},
      {"cfitsio", io::cfitsio_version()},
      {"cpus", std::to_string(core::available_cpus())},
      {"pixel_convention", core::kPixelConvention},
      {"shear_convention", core::kShearConvention},
      {"config_sha256", sha},
  };
  if (options.format == "json") {
    nlohmann::ordered_json j;
    for (const auto& [key, value] : rows) j[key] = value;
    j["configuration"] = config::dump_yaml(settings, /*with_comments=*/false);
    std::cout << j.dump(2) << '\n';
    return;
  }
  for (const auto& [key, value] : rows) std::cout << key << std::string(18 - key.size(), ' ') << value << '\n';
  std::cout << "\n# effective configuration\n" << config::dump_yaml(settings, /*with_comments=*/false);
}

}  // namespace

void register_info(CLI::App& app, const GlobalOptions& global) {
  auto options = std::make_shared<InfoOptions>();
  CLI::App* cmd = app.add_subcommand("info", "Print this client's version and the server's info (--local: this machine's)");
  cmd->add_flag("--local", options->local, "Local versions, CPUs and the effective configuration (no server)");
  options->settings.add_to(*cmd);
  cmd->add_option("--format", options->format, "Output format")->check(CLI::IsMember({"text", "json"}));
  cmd->callback([options, &global] {
    if (options->local) run_info(*options);
    else run_info_remote(*options, global);
  });
}

}  // namespace anacal::cli
