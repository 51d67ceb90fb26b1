#include "info_service.h"

#include <google/protobuf/stubs/common.h>
#include <grpcpp/grpcpp.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cstdlib>
#include <sstream>

#include "anacal/config/config_builder.h"
#include "anacal/core/clock.h"
#include "anacal/core/version.h"
#include "anacal/cosmology/cosmology.h"
#include "anacal/halo/linear_power.h"
#include "anacal/io/fits_image.h"
#include "status_mapping.h"

namespace anacal::server {
namespace {

using anacal::v1::HeaderCard;

HeaderCard::Kind kind_of(const std::string& v) {
  if (v == "true" || v == "false") return HeaderCard::KIND_BOOL;
  long long i = 0;
  if (!v.empty()) {
    const auto [p, ec] = std::from_chars(v.data(), v.data() + v.size(), i);
    if (ec == std::errc() && p == v.data() + v.size()) return HeaderCard::KIND_INT;
    char* end = nullptr;
    std::strtod(v.c_str(), &end);
    if (end == v.c_str() + v.size()) return HeaderCard::KIND_DOUBLE;
  }
  return HeaderCard::KIND_STRING;
}

void flatten(const YAML::Node& node, const std::string& prefix, std::vector<std::pair<std::string, std::string>>& out) {
  for (const auto& kv : node) {
    const std::string key = prefix.empty() ? kv.first.as<std::string>() : prefix + "." + kv.first.as<std::string>();
    if (kv.second.IsMap()) flatten(kv.second, key, out);
    else if (kv.second.IsNull()) out.emplace_back(key, "null");
    else out.emplace_back(key, kv.second.as<std::string>());
  }
}

// Key -> the description above it in the commented dump (up to its "Allowed:" line).
std::map<std::string, std::string> dump_comments(const std::string& commented) {
  std::map<std::string, std::string> comments;
  std::vector<std::string> path;
  std::string block;
  bool allowed = false;
  std::istringstream in(commented);
  std::string line;
  while (std::getline(in, line)) {
    const auto b = line.find_first_not_of(' ');
    if (b == std::string::npos) {
      block.clear();
      allowed = false;
      continue;
    }
    if (line[b] == '#') {
      std::string text = line.substr(b + 1);
      if (!text.empty() && text[0] == ' ') text.erase(0, 1);
      if (text.rfind("Allowed:", 0) == 0) allowed = true;
      if (!allowed) block += (block.empty() ? "" : " ") + text;
      continue;
    }
    const auto colon = line.find(':', b);
    if (colon == std::string::npos) continue;
    const std::size_t depth = b / 2;
    path.resize(std::min(path.size(), depth));
    const std::string key = line.substr(b, colon - b);
    const bool is_map = line.find_first_not_of(' ', colon + 1) == std::string::npos;
    std::string dotted;
    for (const auto& p : path) dotted += p + ".";
    dotted += key;
    if (!is_map) comments[dotted] = block.size() > 240 ? block.substr(0, 237) + "..." : block;
    if (is_map) path.push_back(key);
    block.clear();
    allowed = false;
  }
  return comments;
}

std::string protobuf_version() {
  const int v = GOOGLE_PROTOBUF_VERSION;
  return std::to_string(v / 1000000) + "." + std::to_string(v / 1000 % 1000) + "." + std::to_string(v % 1000);
}

}  // namespace

anacal::v1::BuildInfo build_info() {
  anacal::v1::BuildInfo b;
  b.set_server_version(core::product_version());
  b.set_git_sha(core::git_revision());
  b.set_core_version(core::product_version());
  b.set_grpc_version(grpc::Version());
  b.set_protobuf_version(protobuf_version());
  b.set_fftw_version(core::fftw_library_version());
  b.set_cfitsio_version(io::cfitsio_version());
  return b;
}

std::vector<HeaderCard> settings_cards(const config::Settings& settings) {
  std::vector<std::pair<std::string, std::string>> values;
  flatten(YAML::Load(config::dump_yaml(settings, /*with_comments=*/false)), "", values);
  const auto comments = dump_comments(config::dump_yaml(settings, /*with_comments=*/true));
  std::vector<HeaderCard> cards;
  for (const auto& [key, value] : values) {
    HeaderCard card;
    card.set_key(key);
    card.set_value(value);
    card.set_kind(kind_of(value));
    if (const auto it = comments.find(key); it != comments.end()) card.set_comment(it->second);
    cards.push_back(std::move(card));
  }
  return cards;
}

anacal::v1::Cosmology default_cosmology() {
  const cosmology::CosmologyOptions c;  // astropy Planck18, the analysis default
  const halo::HaloCosmologyParams power;  // sigma8 and n_s of the linear power spectrum
  anacal::v1::Cosmology out;
  out.set_name(c.name);
  out.set_h0(c.h0);
  out.set_om0(c.omega_m0);
  out.set_ob0(c.omega_b0);
  out.set_tcmb0(c.t_cmb0);
  out.set_neff(c.n_eff);
  std::ostringstream m;
  for (std::size_t i = 0; i < c.m_nu_ev.size(); ++i) m << (i ? " " : "") << c.m_nu_ev[i];
  out.set_m_nu(m.str());
  out.set_sigma8(power.sigma8);
  out.set_ns(power.n_s);
  return out;
}

std::string instance_id() {
  char host[256] = {};
  if (::gethostname(host, sizeof host - 1) != 0) host[0] = '\0';
  return std::string(host[0] ? host : "localhost") + ":" + std::to_string(::getpid());
}

grpc::Status InfoServiceImpl::GetServerInfo(grpc::ServerContext*, const anacal::v1::GetServerInfoRequest*,
                                            anacal::v1::ServerInfo* r) {
  try {
    r->set_api_version("anacal.v1");
    *r->mutable_build() = build_info();
    r->set_config_sha256(env_.config_sha256);
    r->set_settings_sha256(env_.default_settings_sha256);
    r->set_psf_description(env_.psf_description);
    r->set_estimator_preset(env_.default_settings.fpfs.preset);
    for (auto& card : settings_cards(env_.default_settings)) *r->add_estimator_settings() = std::move(card);
    r->set_settings_yaml(config::dump_yaml(env_.default_settings, /*with_comments=*/true));
    *r->mutable_cosmology() = default_cosmology();
    r->set_shear_convention(anacal::v1::SHEAR_CONVENTION_GALSIM_PIXEL);
    r->set_shear_convention_text(core::kShearConvention);
    auto* l = r->mutable_limits();
    l->set_max_pixels(env_.limits.max_pixels);
    l->set_max_request_bytes(env_.limits.max_request_bytes);
    l->set_max_upload_bytes(env_.limits.max_upload_bytes);
    l->set_max_spool_bytes(env_.limits.max_spool_bytes);
    l->set_max_spool_bytes_per_client(env_.limits.max_spool_bytes_per_client);
    l->set_max_concurrent_jobs(env_.admission ? env_.admission->slots() : env_.limits.max_concurrent_jobs);
    l->set_max_queued_jobs(env_.admission ? env_.admission->max_queued() : env_.limits.max_queued_jobs);
    l->set_max_message_bytes(env_.limits.max_message_bytes);
    l->set_chunk_bytes(env_.limits.chunk_bytes);
    l->set_upload_ttl_s(env_.limits.upload_ttl_s);
    l->set_stream_stall_s(env_.limits.stream_stall_s);
    l->set_result_ttl_s(env_.limits.result_ttl_s);
    for (const auto& f : env_.features) r->add_features(f);
    r->set_threads(env_.cpus);
    for (const auto& root : env_.paths.roots()) r->add_allowed_roots(root.string());
    r->set_instance_id(instance_id());
    r->set_uptime_s(core::seconds_since(env_.started));
    r->set_requests_served(env_.requests_served ? env_.requests_served->load() : 0);
    return grpc::Status::OK;
  } catch (...) {
    return status_of_current_exception({.call = "GetServerInfo", .logger = env_.logger});
  }
}

}  // namespace anacal::server
