#include "anacal/fit/fit_io.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <string_view>

#include "anacal/analysis/profile_io.h"
#include "anacal/core/error.h"
#include "anacal/io/table.h"

namespace anacal::fit {
namespace {

[[noreturn]] void invalid(const std::string& message) { core::fail(core::ErrorCode::kInvalidArgument, message); }

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string> split(std::string_view line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    out.emplace_back(trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

// Non-comment, non-blank lines with their 1-based line numbers.
std::vector<std::pair<int, std::string>> content_lines(const std::string& path) {
  std::ifstream in(path);
  if (!in) core::fail(core::ErrorCode::kNotFound, path + ": cannot open the file");
  std::vector<std::pair<int, std::string>> lines;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const std::string_view t = trim(line);
    if (t.empty() || t.front() == '#') continue;
    lines.emplace_back(number, std::string(t));
  }
  if (in.bad()) core::fail(core::ErrorCode::kDataLoss, path + ": read error");
  return lines;
}

// A number, or "nan"/"inf" spelled out (kept, so that validation can name them).
double parse_number(const std::string& text, const std::string& path, int line, const std::string& column) {
  double v = 0;
  const char* first = text.data();
  const char* last = first + text.size();
  if (!text.empty() && *first == '+') ++first;
  const auto [ptr, ec] = std::from_chars(first, last, v);
  if (ec != std::errc() || ptr != last || text.empty())
    invalid(path + ":" + std::to_string(line) + ": column " + column + ": not a number ('" + text + "')");
  return v;
}

struct Table {
  std::map<std::string, std::vector<double>> columns;
};

Table read_table(const std::string& path, const std::vector<std::string>& wanted) {
  const auto lines = content_lines(path);
  if (lines.empty()) invalid(path + ": no header line");
  const std::vector<std::string> header = split(lines[0].second);
  std::map<std::string, std::size_t> index;
  for (std::size_t i = 0; i < header.size(); ++i) index[header[i]] = i;
  Table t;
  for (const std::string& name : wanted)
    if (index.count(name)) t.columns[name] = {};
  for (std::size_t l = 1; l < lines.size(); ++l) {
    const std::vector<std::string> cells = split(lines[l].second);
    if (cells.size() != header.size())
      invalid(path + ":" + std::to_string(lines[l].first) + ": " + std::to_string(cells.size()) + " fields, the header has " +
              std::to_string(header.size()));
    for (auto& [name, values] : t.columns) values.push_back(parse_number(cells[index[name]], path, lines[l].first, name));
  }
  return t;
}

std::vector<double> take(Table& t, const std::string& name, const std::string& path) {
  auto it = t.columns.find(name);
  if (it == t.columns.end()) invalid(path + ": missing column '" + name + "'");
  return std::move(it->second);
}


bool is_ecsv(const std::string& path) {
  std::ifstream in(path);
  std::string first;
  return in && std::getline(in, first) && first.rfind("# %ECSV", 0) == 0;
}

// An ECSV profile's columns by our or CLMM's names; radii must be in arcsec.
Table read_ecsv_profile(const std::string& path) {
  const io::Table e = io::read_ecsv(path);
  Table t;
  if (e.find("r_lo") && !e.find("theta_lo"))
    invalid(path + ": the radii are in Mpc (r_lo, r_hi); the fit takes arcsec radii: write the profile with --radius-unit arcsec");
  const std::vector<std::pair<const char*, const char*>> names = {
      {"theta_lo", "radius_min"}, {"theta_hi", "radius_max"}, {"g_t", "gt"}, {"g_t_err", "gt_err"}, {"sigma", nullptr}};
  for (const auto& [ours, clmm] : names) {
    const io::Column* c = e.find(ours);
    if (!c && clmm) c = e.find(clmm);
    if (!c) continue;
    if ((std::string(ours) == "theta_lo" || std::string(ours) == "theta_hi") && c->unit != "arcsec")
      invalid(path + ": column '" + c->name + "' is in '" + c->unit +
              "'; the fit takes arcsec radii: write the profile with --radius-unit arcsec");
    t.columns[ours] = e.as_double(c->name);
  }
  return t;
}

}  // namespace

ProfileData read_profile_csv(const std::string& path) {
  Table t = is_ecsv(path) ? read_ecsv_profile(path) : read_table(path, {"theta_lo", "theta_hi", "g_t", "g_t_err", "sigma", "r_lo", "radius_min"});
  if (!is_ecsv(path)) {
    if (t.columns.count("r_lo") && !t.columns.count("theta_lo"))
      invalid(path + ": the radii are in Mpc (r_lo, r_hi); the fit takes arcsec radii: write the profile with --radius-unit arcsec");
    if (t.columns.count("radius_min") && !t.columns.count("theta_lo"))
      invalid(path + ": a CLMM-style CSV does not say its radius unit; give the fit an ECSV profile (-o P.ecsv) or the default style");
  }
  ProfileData d;
  d.source = path;
  d.theta_lo = take(t, "theta_lo", path);
  d.theta_hi = take(t, "theta_hi", path);
  d.g_t = take(t, "g_t", path);
  if (t.columns.count("g_t_err")) d.sigma = take(t, "g_t_err", path);
  else if (t.columns.count("sigma")) d.sigma = take(t, "sigma", path);
  if (d.g_t.empty()) invalid(path + ": the profile has no rows");
  return d;
}

std::vector<std::size_t> drop_empty_bins(ProfileData& d) {
  std::vector<std::size_t> dropped;
  const std::size_t n = d.g_t.size();
  std::vector<std::size_t> keep;
  for (std::size_t b = 0; b < n; ++b) (std::isnan(d.g_t[b]) ? dropped : keep).push_back(b);
  if (dropped.empty()) return dropped;
  if (keep.empty()) invalid(d.source + ": every bin of the profile is empty (g_t = NaN)");
  auto pick = [&](std::vector<double>& v) {
    if (v.size() != n) return;
    std::vector<double> out;
    for (std::size_t b : keep) out.push_back(v[b]);
    v = std::move(out);
  };
  pick(d.theta_lo);
  pick(d.theta_hi);
  pick(d.g_t);
  pick(d.sigma);
  if (d.covariance.size() == n * n) d.covariance = covariance_for_kept_bins(std::move(d.covariance), n, dropped, d.source);
  return dropped;
}

std::vector<double> covariance_for_kept_bins(std::vector<double> c, std::size_t n, const std::vector<std::size_t>& dropped,
                                             const std::string& source) {
  const std::size_t m = n - dropped.size();
  if (c.size() == m * m) return c;
  if (c.size() != n * n)
    invalid(source + ": the covariance has " + std::to_string(c.size()) + " entries; expected " + std::to_string(n) +
            " x " + std::to_string(n) + " (all bins) or " + std::to_string(m) + " x " + std::to_string(m) +
            " (the bins with sources)");
  std::vector<bool> gone(n, false);
  for (std::size_t b : dropped) gone[b] = true;
  std::vector<double> out;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j)
      if (!gone[i] && !gone[j]) out.push_back(c[i * n + j]);
  return out;
}

std::vector<double> read_covariance_csv(const std::string& path, std::size_t expected) {
  analysis::Covariance c = analysis::read_covariance_csv(path, expected);
  validate_covariance(c.values, path);
  return std::move(c.values);
}

BiasTable read_bias_csv(const std::string& path) {
  Table t = read_table(path, {"g_true", "m", "sigma_m"});
  BiasTable b;
  b.g_true = take(t, "g_true", path);
  b.m = take(t, "m", path);
  b.sigma_m = take(t, "sigma_m", path);
  return b;
}

}  // namespace anacal::fit
