#include <string>
#include <string_view>
#include <vector>

#include "anacal/config/config_builder.h"
#include "anacal/core/sha256.h"
#include "keys.h"

namespace anacal::config {
namespace {

std::vector<std::string> split_key(const std::string& key) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (std::size_t dot; (dot = key.find('.', start)) != std::string::npos; start = dot + 1)
    parts.push_back(key.substr(start, dot - start));
  parts.push_back(key.substr(start));
  return parts;
}

std::string section_comment(const std::string& section) {
  if (section == "fpfs") return "FPFS shear estimator (names follow AnaCal 0.7.1's FpfsConfig).";
  if (section == "observation") return "The image: pixel scale, zero point, noise and PSF.";
  if (section == "observation.psf") return "PSF used for deconvolution.";
  return "";
}

constexpr std::string_view kHeader =
    "# anacald settings: the FPFS estimator and the observation (`anacal-cli config dump`).\n"
    "# Precedence, lowest first: built-in defaults < YAML files (in the order given) < --set key=value.\n"
    "# A `preset` (the last one given wins) first resets every fpfs.* key; all other keys then apply\n"
    "# in order. Keys nest as below or are dotted (fpfs.snr_min: 10); --set also takes bare names when\n"
    "# unambiguous (--set snr_min=10). Unknown keys, wrong types and out-of-range values are errors.\n"
    "#\n"
    "# Threshold units (fpfs.threshold_units). absolute (preset anacal071, as AnaCal 0.7.1): c0,\n"
    "# omega_r2, v_min, omega_v and also the dimensionless r2_min are multiplied by\n"
    "# zero_point_ratio = 10^((mag_zero - 30)/2.5); m00_max is never rescaled. sigma (preset\n"
    "# paper_table1): c0 and omega_r2 are multiples of sigma0, v_min and omega_v of sigma_v, the\n"
    "# measured noise of the modes (computed with twice the pixel variance). snr_min and fthres are\n"
    "# in units of sigma0 either way.\n"
    "#\n"
    "# The settings SHA-256 identifies the effective values only: it is computed over this dump\n"
    "# without comments.\n";

}  // namespace

std::string dump_yaml(const Settings& settings, bool with_comments) {
  std::string out;
  if (with_comments) {
    out += kHeader;
    out += "# sha256: " + settings_sha256(settings) + "\n";
  }
  std::vector<std::string> open_sections;
  for (const auto& spec : detail::key_specs()) {
    std::vector<std::string> parts = split_key(spec.key);
    const std::string name = parts.back();
    parts.pop_back();
    std::size_t common = 0;
    while (common < parts.size() && common < open_sections.size() && parts[common] == open_sections[common]) ++common;
    open_sections.resize(common);
    for (std::size_t depth = common; depth < parts.size(); ++depth) {
      open_sections.push_back(parts[depth]);
      const std::string indent(2 * depth, ' ');
      if (with_comments) {
        std::string dotted;
        for (const auto& p : open_sections) dotted += (dotted.empty() ? "" : ".") + p;
        out += "\n" + indent + "# " + section_comment(dotted) + "\n";
      }
      out += indent + parts[depth] + ":\n";
    }
    const std::string indent(2 * parts.size(), ' ');
    if (with_comments) {
      if (parts.empty()) out += "\n";
      for (const auto& line : spec.comment) out += indent + "# " + line + "\n";
      out += indent + "# Allowed: " + spec.allowed + ".\n";
    }
    out += indent + name + ": " + spec.yaml_value(settings) + "\n";
  }
  return out;
}

std::string settings_sha256(const Settings& settings) { return core::sha256_hex(dump_yaml(settings, false)); }

}  // namespace anacal::config
