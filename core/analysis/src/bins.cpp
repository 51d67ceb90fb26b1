#include "anacal/analysis/bins.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <sstream>

#include "anacal/core/error.h"

namespace anacal::analysis {
namespace {

[[noreturn]] void bad_spec(std::string_view spec, const std::string& why) {
  core::fail(core::ErrorCode::kInvalidArgument,
             "bins '" + std::string(spec) + "': " + why +
                 " (expected linear:LO:HI:N, log:LO:HI:N or edges:A,B,C,...)");
}

double parse_number(std::string_view spec, std::string_view s) {
  while (!s.empty() && s.front() == ' ') s.remove_prefix(1);
  while (!s.empty() && s.back() == ' ') s.remove_suffix(1);
  double v = 0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || ptr != s.data() + s.size() || !std::isfinite(v))
    bad_spec(spec, std::string("'").append(s).append("' is not a finite number"));
  return v;
}

std::vector<std::string_view> split(std::string_view s, char sep) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= s.size(); ++i) {
    if (i == s.size() || s[i] == sep) {
      out.push_back(s.substr(start, i - start));
      start = i + 1;
    }
  }
  return out;
}

std::string check_edges(const std::vector<double>& e) {
  if (e.size() < 2) return "needs at least 2 edges";
  for (std::size_t i = 0; i < e.size(); ++i) {
    if (!std::isfinite(e[i]) || e[i] < 0) return "edge " + std::to_string(i) + " must be finite and >= 0";
    if (i > 0 && !(e[i] > e[i - 1])) return "edges must increase strictly (edge " + std::to_string(i) + ")";
  }
  return {};
}

}  // namespace

BinSpec BinSpec::parse(std::string_view spec) {
  BinSpec out;
  out.text = std::string(spec);
  const std::size_t colon = spec.find(':');
  if (colon == std::string_view::npos) bad_spec(spec, "no kind");
  const std::string_view kind = spec.substr(0, colon), rest = spec.substr(colon + 1);
  if (kind == "edges") {
    for (std::string_view part : split(rest, ',')) out.edges.push_back(parse_number(spec, part));
  } else if (kind == "linear" || kind == "log") {
    const auto parts = split(rest, ':');
    if (parts.size() != 3) bad_spec(spec, "needs LO:HI:N");
    const double lo = parse_number(spec, parts[0]), hi = parse_number(spec, parts[1]);
    const double n = parse_number(spec, parts[2]);
    if (!(n >= 1) || n != std::floor(n) || n > 100000) bad_spec(spec, "N must be an integer in [1, 100000]");
    if (!(hi > lo) || lo < 0) bad_spec(spec, "needs 0 <= LO < HI");
    if (kind == "log" && !(lo > 0)) bad_spec(spec, "log bins need LO > 0");
    const int nb = static_cast<int>(n);
    for (int i = 0; i <= nb; ++i) {
      const double f = static_cast<double>(i) / nb;
      double e = kind == "linear" ? lo + (hi - lo) * f : lo * std::pow(hi / lo, f);
      if (i == 0) e = lo;
      if (i == nb) e = hi;
      out.edges.push_back(e);
    }
  } else {
    bad_spec(spec, "unknown kind '" + std::string(kind) + "'");
  }
  if (const std::string why = check_edges(out.edges); !why.empty()) bad_spec(spec, why);
  return out;
}

RadialBins::RadialBins(std::vector<double> edges_arcsec) : edges_(std::move(edges_arcsec)) {
  if (const std::string why = check_edges(edges_); !why.empty())
    core::fail(core::ErrorCode::kInvalidArgument, "radial bins: " + why);
}

RadialBins RadialBins::paper_default() { return RadialBins(BinSpec::parse("linear:15:495:15").edges); }

RadialBins RadialBins::from_spec(const BinSpec& spec, BinUnit unit, std::optional<double> z_lens,
                                 const cosmology::Cosmology& cosmology, cosmology::ConstantSet constants) {
  if (unit == BinUnit::kArcsec) return RadialBins(spec.edges);
  if (!z_lens || !std::isfinite(*z_lens) || !(*z_lens > 0))
    core::fail(core::ErrorCode::kInvalidArgument, "bins '" + spec.text + "' in Mpc need z_lens > 0 to convert to arcsec");
  std::vector<double> edges;
  for (double r : spec.edges) edges.push_back(cosmology.mpc_to_arcsec(r, *z_lens, constants));
  return RadialBins(std::move(edges));
}

int RadialBins::find(double theta) const {
  if (!(theta >= edges_.front()) || !(theta < edges_.back())) return -1;
  const auto it = std::upper_bound(edges_.begin(), edges_.end(), theta);
  return static_cast<int>(it - edges_.begin()) - 1;
}

BinUnit parse_bin_unit(std::string_view unit) {
  if (unit == "arcsec") return BinUnit::kArcsec;
  if (unit == "mpc" || unit == "Mpc") return BinUnit::kMpc;
  core::fail(core::ErrorCode::kInvalidArgument, "bins unit '" + std::string(unit) + "': expected arcsec or mpc");
}

}  // namespace anacal::analysis
