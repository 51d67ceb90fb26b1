// `anacal-cli info`: product identity, library versions, CPUs and the effective configuration.
#include <google/protobuf/stubs/common.h>
#include <grpcpp/grpcpp.h>

#include <iostream>
#include <nlohmann/json.hpp>

#include "anacal/config/config_builder.h"
#include "anacal/core/threads.h"
#include "anacal/core/version.h"
#include "anacal/io/fits_image.h"
#include "commands.h"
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
};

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

void register_info(CLI::App& app, const GlobalOptions&) {
  auto options = std::make_shared<InfoOptions>();
  CLI::App* cmd = app.add_subcommand("info", "Print versions, CPUs and the effective configuration");
  options->settings.add_to(*cmd);
  cmd->add_option("--format", options->format, "Output format")->check(CLI::IsMember({"text", "json"}));
  cmd->callback([options] { run_info(*options); });
}

}  // namespace anacal::cli
