// One realisation's result as a small JSON file: every sum as the 32 hex digits of its exact
// state, so results read back, resume and merge bit for bit. Written to a temporary name and
// renamed (io::AtomicOutput).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "anacal/core/error.h"
#include "anacal/io/atomic_file.h"
#include "anacal/validation/cluster_validation.h"

namespace anacal::validation {
namespace {

using analysis::ExactSum;
using core::ErrorCode;
using nlohmann::json;

json sums_json(const analysis::ProfileSums& p) {
  json bins = json::array();
  for (std::size_t b = 0; b < p.size(); ++b) {
    const analysis::BinSums& s = p.bin(b);
    bins.push_back({s.count, s.w.to_hex(), s.e_t.to_hex(), s.e_x.to_hex(), s.r_t.to_hex(), s.r_x.to_hex(),
                    s.e_t2.to_hex(), s.e_x2.to_hex(), s.theta.to_hex(), s.r_t_theta.to_hex()});
  }
  json model = json::array();
  for (const ExactSum& w : p.model_weights()) model.push_back(w.to_hex());
  return {{"edges", p.bins().edges()}, {"outside", p.outside()}, {"bins", bins}, {"model", model}};
}

json histogram_json(const ResponseHistogram& h) {
  json sr = json::array(), sr2 = json::array();
  for (std::size_t b = 0; b < h.count.size(); ++b) {
    sr.push_back(h.sum_r[b].to_hex());
    sr2.push_back(h.sum_r2[b].to_hex());
  }
  return {{"edges", h.edges}, {"count", h.count}, {"sum_r", sr}, {"sum_r2", sr2}};
}

[[noreturn]] void bad(const std::string& source, const std::string& what) {
  core::fail(ErrorCode::kDataLoss, source + ": " + what);
}

analysis::ProfileSums sums_from_json(const json& j, const std::vector<double>& edges, const std::string& source) {
  if (j.at("edges").get<std::vector<double>>() != edges) bad(source, "radial bin edges differ from the configuration's");
  analysis::ProfileSums p{analysis::RadialBins(edges)};
  const json& bins = j.at("bins");
  if (bins.size() != p.size()) bad(source, "wrong number of profile bins");
  for (std::size_t b = 0; b < p.size(); ++b) {
    const json& row = bins[b];
    if (!row.is_array() || row.size() != 10) bad(source, "profile bin " + std::to_string(b) + " has not 10 fields");
    analysis::BinSums& s = p.mutable_bin(b);
    s.count = row[0].get<std::int64_t>();
    ExactSum* dst[9] = {&s.w, &s.e_t, &s.e_x, &s.r_t, &s.r_x, &s.e_t2, &s.e_x2, &s.theta, &s.r_t_theta};
    for (std::size_t i = 0; i < 9; ++i) *dst[i] = ExactSum::from_hex(row[i + 1].get<std::string>());
  }
  const json& model = j.at("model");
  auto& w = p.mutable_model_weights();
  if (model.size() != w.size()) bad(source, "wrong number of model weights");
  for (std::size_t k = 0; k < w.size(); ++k) w[k] = ExactSum::from_hex(model[k].get<std::string>());
  p.set_outside(j.at("outside").get<std::int64_t>());
  return p;
}

ResponseHistogram histogram_from_json(const json& j, const std::vector<double>& edges, const std::string& source) {
  if (j.at("edges").get<std::vector<double>>() != edges) bad(source, "response histogram edges differ from the configuration's");
  ResponseHistogram h(edges);
  const auto count = j.at("count").get<std::vector<std::int64_t>>();
  const json& sr = j.at("sum_r");
  const json& sr2 = j.at("sum_r2");
  if (count.size() != h.count.size() || sr.size() != h.count.size() || sr2.size() != h.count.size())
    bad(source, "response histogram of the wrong size");
  h.count = count;
  for (std::size_t b = 0; b < count.size(); ++b) {
    h.sum_r[b] = ExactSum::from_hex(sr[b].get<std::string>());
    h.sum_r2[b] = ExactSum::from_hex(sr2[b].get<std::string>());
  }
  return h;
}

}  // namespace

std::string cluster_result_file_name(double mass, ClusterLensMode mode, int realisation) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "cluster_M%.6e_%s_r%06d.json", mass, std::string(to_string(mode)).c_str(), realisation);
  return buf;
}

std::string format_cluster_result(const ClusterRealisationResult& r) {
  json members = json::array();
  for (const ClusterMemberSums& m : r.members)
    members.push_back({{"detections", m.detections},
                       {"sources", m.sources},
                       {"profile", sums_json(m.profile)},
                       {"response_radius", histogram_json(m.by_radius)},
                       {"response_kappa", histogram_json(m.by_kappa)}});
  const json j = {{"format", "anacal-cluster-realisation-v1"},
                  {"fingerprint", r.fingerprint},
                  {"mass", r.mass},
                  {"concentration", r.concentration},
                  {"realisation", r.realisation},
                  {"lens_mode", std::string(to_string(r.mode))},
                  {"seed", r.seed},
                  {"simulate_seconds", r.simulate_seconds},
                  {"measure_seconds", r.measure_seconds},
                  {"host", r.host},
                  {"members", members}};
  return j.dump() + "\n";
}

ClusterRealisationResult parse_cluster_result(std::string_view text, const ClusterValidationConfig& config,
                                              const std::string& source) {
  ClusterRealisationResult r;
  try {
    const json j = json::parse(text);
    if (j.at("format").get<std::string>() != "anacal-cluster-realisation-v1") bad(source, "unknown format");
    r.fingerprint = j.at("fingerprint").get<std::string>();
    r.mass = j.at("mass").get<double>();
    r.concentration = j.at("concentration").get<double>();
    r.realisation = j.at("realisation").get<int>();
    r.mode = cluster_lens_mode_from_string(j.at("lens_mode").get<std::string>());
    r.seed = j.at("seed").get<std::uint64_t>();
    r.simulate_seconds = j.at("simulate_seconds").get<double>();
    r.measure_seconds = j.at("measure_seconds").get<double>();
    r.host = j.value("host", "");
    const json& members = j.at("members");
    const std::size_t expected = static_cast<std::size_t>(cluster_member_count(config));
    if (members.size() != expected)
      bad(source, "expected " + std::to_string(expected) + " members (the images of one realisation, design " +
                      std::string(to_string(config.design)) + ")");
    r.members.resize(expected);
    for (std::size_t k = 0; k < expected; ++k) {
      const json& m = members[k];
      r.members[k].detections = m.at("detections").get<std::int64_t>();
      r.members[k].sources = m.at("sources").get<std::int64_t>();
      r.members[k].profile = sums_from_json(m.at("profile"), stored_profile_edges(config), source);
      r.members[k].by_radius = histogram_from_json(m.at("response_radius"), config.bin_edges_arcsec, source);
      r.members[k].by_kappa = histogram_from_json(m.at("response_kappa"), config.kappa_edges, source);
    }
  } catch (const json::exception& e) {
    bad(source, std::string("malformed result (") + e.what() + ")");
  } catch (const core::Error& e) {
    if (e.code() == ErrorCode::kDataLoss) throw;
    bad(source, e.what());
  }
  return r;
}

void write_cluster_result(const std::string& dir, const ClusterRealisationResult& result) {
  const std::string path = (std::filesystem::path(dir) / cluster_result_file_name(result.mass, result.mode, result.realisation)).string();
  io::AtomicOutput out(path, /*overwrite=*/true);
  {
    std::ofstream f(out.temp_path(), std::ios::binary);
    f << format_cluster_result(result);
    f.flush();
    if (!f) core::fail(ErrorCode::kPermissionDenied, path + ": write failed");
  }
  out.commit();
}

std::optional<ClusterRealisationResult> read_cluster_result(const std::string& dir, const ClusterValidationConfig& config,
                                                            const ClusterUnit& unit) {
  const lensing::TableHalo& h = config.haloes.at(static_cast<std::size_t>(unit.halo));
  const std::string path = (std::filesystem::path(dir) / cluster_result_file_name(h.m200c_msun, unit.mode, unit.realisation)).string();
  std::ifstream f(path, std::ios::binary);
  if (!f) return std::nullopt;
  std::ostringstream ss;
  ss << f.rdbuf();
  ClusterRealisationResult r = parse_cluster_result(ss.str(), config, path);
  if (r.fingerprint != cluster_fingerprint(config))
    core::fail(ErrorCode::kFailedPrecondition,
               path + ": made with another configuration (fingerprint " + r.fingerprint.substr(0, 12) +
                   "...); use another --results-dir or the same options");
  if (std::fabs(r.mass / h.m200c_msun - 1) > 1e-9 || std::fabs(r.concentration - h.c200c) > 1e-12 ||
      r.realisation != unit.realisation || r.mode != unit.mode)
    core::fail(ErrorCode::kFailedPrecondition, path + ": holds another unit (mass, concentration, realisation or mode)");
  return r;
}

}  // namespace anacal::validation
