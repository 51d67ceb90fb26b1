#include "anacal/analysis/profile_io.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include "anacal/core/error.h"
#include "anacal/core/number_text.h"
#include "anacal/io/atomic_file.h"
#include "anacal/io/table.h"

namespace anacal::analysis {
namespace {

using core::ErrorCode;

std::string num(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return core::format_shortest(v);
}

std::string trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return std::string(s);
}

std::vector<std::string> split_commas(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= line.size(); ++i)
    if (i == line.size() || line[i] == ',') {
      out.push_back(trim(std::string_view(line).substr(start, i - start)));
      start = i + 1;
    }
  return out;
}

bool parse_double(const std::string& s, double& v) {
  if (s == "nan" || s == "NaN") return v = std::nan(""), true;
  if (s == "inf") return v = INFINITY, true;
  if (s == "-inf") return v = -INFINITY, true;
  const char* b = s.data();
  if (!s.empty() && s[0] == '+') ++b;
  const auto [p, ec] = std::from_chars(b, s.data() + s.size(), v);
  return !s.empty() && ec == std::errc() && p == s.data() + s.size();
}

[[noreturn]] void bad_line(const std::string& path, std::size_t line, const std::string& why) {
  core::fail(ErrorCode::kInvalidArgument, path + ":" + std::to_string(line) + ": " + why);
}

// Writes through AtomicOutput; `body` fills the stream.
template <typename F>
void write_atomic(const std::string& path, bool overwrite, F&& body) {
  io::AtomicOutput out(path, overwrite);
  {
    std::ofstream f(out.temp_path());
    if (!f) core::fail(ErrorCode::kPermissionDenied, path + ": cannot write");
    body(f);
    f.flush();
    if (!f) core::fail(ErrorCode::kInternal, path + ": write failed");
  }
  out.commit();
}

void write_meta(std::ostream& f, const Metadata& meta) {
  for (const auto& [k, v] : meta) f << "# " << k << ": " << v << '\n';
}

std::string join(const std::vector<double>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i) s += ',';
    s += num(v[i]);
  }
  return s;
}

std::vector<double> parse_list(const std::string& path, const std::string& key, const std::string& text) {
  std::vector<double> out;
  for (const std::string& part : split_commas(text)) {
    double v;
    if (!parse_double(part, v)) core::fail(ErrorCode::kInvalidArgument, path + ": '# " + key + ":' has '" + part + "', not a number");
    out.push_back(v);
  }
  return out;
}

std::ifstream open_input(const std::string& path) {
  if (!std::filesystem::exists(path)) core::fail(ErrorCode::kNotFound, path + ": no such file");
  std::ifstream f(path);
  if (!f) core::fail(ErrorCode::kPermissionDenied, path + ": cannot read");
  return f;
}

}  // namespace

void write_profile_csv(const std::string& path, const Profile& p, const Metadata& meta, bool overwrite) {
  write_atomic(path, overwrite, [&](std::ostream& f) {
    f << "# anacal tangential shear profile v1\n";
    write_meta(f, meta);
    f << "# error_method: " << to_string(p.error_method) << '\n';
    if (p.error_method == ErrorMethod::kBootstrap)
      f << "# bootstrap_samples: " << p.bootstrap_samples << "\n# bootstrap_seed: " << p.seed << '\n';
    f << "# resampling_units: " << p.num_catalogues << '\n';
    f << "# global_r_t: " << num(p.global_r_t) << '\n';
    f << "# g_t = sum(e_T)/sum(R_T) per bin; g_t_global uses global_r_t; theta_mean is R_T-weighted [arcsec]\n";
    f << "theta_lo,theta_hi,theta_mean,g_t,g_t_err,g_x,g_x_err,r_t,n_sources,g_t_global,g_x_global,r_x,sum_r_t,sum_w\n";
    for (const ProfileBin& b : p.bins)
      f << num(b.theta_lo) << ',' << num(b.theta_hi) << ',' << num(b.theta_mean) << ',' << num(b.g_t) << ','
        << num(b.g_t_err) << ',' << num(b.g_x) << ',' << num(b.g_x_err) << ',' << num(b.r_t) << ',' << b.n_sources
        << ',' << num(b.g_t_global) << ',' << num(b.g_x_global) << ',' << num(b.r_x) << ',' << num(b.sum_r_t) << ','
        << num(b.sum_w) << '\n';
  });
}

ProfileFormat parse_profile_format(const std::string& text, const std::string& path) {
  if (text == "csv") return ProfileFormat::kCsv;
  if (text == "commented-csv") return ProfileFormat::kCommentedCsv;
  if (text == "ecsv") return ProfileFormat::kEcsv;
  if (text == "auto") {
    const std::string ext = std::filesystem::path(path).extension().string();
    return ext == ".ecsv" || ext == ".ECSV" ? ProfileFormat::kEcsv : ProfileFormat::kCsv;
  }
  core::fail(ErrorCode::kInvalidArgument, "--format '" + text + "': expected auto, csv, commented-csv or ecsv");
}

ProfileStyle parse_profile_style(const std::string& text) {
  if (text == "anacal") return ProfileStyle::kAnacal;
  if (text == "clmm") return ProfileStyle::kClmm;
  core::fail(ErrorCode::kInvalidArgument, "--style '" + text + "': expected anacal or clmm");
}

namespace {

// The profile's columns in the order of the style, with their units and descriptions.
io::Table profile_columns(const Profile& p, const ProfileTableOptions& o) {
  if (o.radius_mpc && !(std::isfinite(o.arcsec_per_mpc) && o.arcsec_per_mpc > 0))
    core::fail(ErrorCode::kInvalidArgument, "profile radii in Mpc need arcsec per Mpc > 0");
  const double to_r = o.radius_mpc ? 1.0 / o.arcsec_per_mpc : 1.0;
  auto col = [&](double ProfileBin::*field, double scale = 1.0) {
    std::vector<double> v;
    for (const ProfileBin& b : p.bins) v.push_back(b.*field * scale);
    return v;
  };
  std::vector<std::int64_t> n;
  for (const ProfileBin& b : p.bins) n.push_back(b.n_sources);
  const std::string r_unit = o.radius_mpc ? "Mpc" : "arcsec";
  const std::string r_what = o.radius_mpc ? " (physical Mpc at z_lens)" : "";
  const bool clmm = o.style == ProfileStyle::kClmm;
  const bool mpc_names = o.radius_mpc && !clmm;
  io::Table t;
  t.add(clmm ? "radius_min" : mpc_names ? "r_lo" : "theta_lo", col(&ProfileBin::theta_lo, to_r), r_unit,
        "inner bin edge" + r_what);
  if (clmm)
    t.add("radius", col(&ProfileBin::theta_mean, to_r), r_unit, "R_T-weighted mean radius of the bin" + r_what);
  t.add(clmm ? "radius_max" : mpc_names ? "r_hi" : "theta_hi", col(&ProfileBin::theta_hi, to_r), r_unit,
        "outer bin edge" + r_what);
  if (!clmm)
    t.add(mpc_names ? "r_mean" : "theta_mean", col(&ProfileBin::theta_mean, to_r), r_unit,
          "R_T-weighted mean radius of the bin" + r_what);
  t.add(clmm ? "gt" : "g_t", col(&ProfileBin::g_t), "", "reduced tangential shear sum(e_T) / sum(R_T) of the bin");
  t.add(clmm ? "gt_err" : "g_t_err", col(&ProfileBin::g_t_err), "", "error of g_t (the profile's error method)");
  t.add(clmm ? "gx" : "g_x", col(&ProfileBin::g_x), "", "cross shear sum(e_X) / sum(R_X) (null test)");
  t.add(clmm ? "gx_err" : "g_x_err", col(&ProfileBin::g_x_err), "", "error of g_x");
  if (clmm) t.add("n_src", n, "", "sources in the bin");
  t.add("r_t", col(&ProfileBin::r_t), "", "mean tangential shear response per source");
  if (!clmm) t.add("n_sources", n, "", "sources in the bin");
  t.add("g_t_global", col(&ProfileBin::g_t_global), "", "g_t with the global mean response (comparison only)");
  t.add("g_x_global", col(&ProfileBin::g_x_global), "", "g_x with the global mean response (comparison only)");
  t.add("r_x", col(&ProfileBin::r_x), "", "mean cross shear response per source");
  t.add("sum_r_t", col(&ProfileBin::sum_r_t), "", "sum of R_T over the bin's sources");
  t.add("sum_w", col(&ProfileBin::sum_w), "", "sum of the FPFS weights w over the bin's sources");
  return t;
}

// A metadata value typed for the ECSV meta: integer, finite float, else text.
io::HeaderValue meta_value(const std::string& v) {
  std::int64_t i = 0;
  if (auto [p, ec] = std::from_chars(v.data(), v.data() + v.size(), i); !v.empty() && ec == std::errc() && p == v.data() + v.size())
    return i;
  double d = 0;
  if (auto [p, ec] = std::from_chars(v.data(), v.data() + v.size(), d);
      !v.empty() && ec == std::errc() && p == v.data() + v.size() && std::isfinite(d))
    return d;
  return v;
}

}  // namespace

void write_profile_table(const std::string& path, const Profile& p, const Metadata& meta, const ProfileTableOptions& o,
                         bool overwrite) {
  if (o.format == ProfileFormat::kCommentedCsv && o.style == ProfileStyle::kAnacal && !o.radius_mpc)
    return write_profile_csv(path, p, meta, overwrite);
  io::Table t = profile_columns(p, o);
  if (o.format == ProfileFormat::kEcsv) {
    io::Header& h = t.header();
    h.set("TITLE", "anacal tangential shear profile v1");
    for (const auto& [k, v] : meta) h.set(k, meta_value(v));
    h.set("error_method", to_string(p.error_method));
    if (p.error_method == ErrorMethod::kBootstrap) {
      h.set("bootstrap_samples", p.bootstrap_samples);
      h.set("bootstrap_seed", static_cast<std::int64_t>(p.seed));
    }
    h.set("resampling_units", p.num_catalogues);
    if (std::isfinite(p.global_r_t)) h.set("global_r_t", p.global_r_t);
    h.set("radius_unit", o.radius_mpc ? "Mpc" : "arcsec");
    if (o.radius_mpc) h.set("arcsec_per_mpc", o.arcsec_per_mpc);
    h.set("style", o.style == ProfileStyle::kClmm ? "clmm" : "anacal");
    if (!p.empty_bins.empty()) {
      std::string list;
      for (std::size_t b : p.empty_bins) list += (list.empty() ? "" : ",") + std::to_string(b);
      h.set("empty_bins", list);
    }
    io::write_ecsv(path, t, overwrite);
    return;
  }
  const bool commented = o.format == ProfileFormat::kCommentedCsv;
  write_atomic(path, overwrite, [&](std::ostream& f) {
    if (commented) {
      f << "# anacal tangential shear profile v1\n";
      write_meta(f, meta);
      f << "# error_method: " << to_string(p.error_method) << '\n';
      if (p.error_method == ErrorMethod::kBootstrap)
        f << "# bootstrap_samples: " << p.bootstrap_samples << "\n# bootstrap_seed: " << p.seed << '\n';
      f << "# resampling_units: " << p.num_catalogues << '\n';
      f << "# global_r_t: " << num(p.global_r_t) << '\n';
      f << "# radius_unit: " << (o.radius_mpc ? "Mpc" : "arcsec") << '\n';
      if (o.radius_mpc) f << "# arcsec_per_mpc: " << num(o.arcsec_per_mpc) << '\n';
    }
    const auto& cols = t.columns();
    for (std::size_t c = 0; c < cols.size(); ++c) f << (c ? "," : "") << cols[c].name;
    f << '\n';
    for (std::size_t r = 0; r < t.num_rows(); ++r) {
      for (std::size_t c = 0; c < cols.size(); ++c) {
        if (c) f << ',';
        if (const auto* d = std::get_if<std::vector<double>>(&cols[c].data)) f << num((*d)[r]);
        else f << std::get<std::vector<std::int64_t>>(cols[c].data)[r];
      }
      f << '\n';
    }
  });
}

std::vector<double> CsvTable::column(const std::string& name) const {
  for (std::size_t c = 0; c < columns.size(); ++c)
    if (columns[c] == name) {
      std::vector<double> out;
      for (const auto& r : rows) out.push_back(r[c]);
      return out;
    }
  core::fail(ErrorCode::kInvalidArgument, path + ": no column '" + name + "'");
}

bool CsvTable::has(const std::string& name) const {
  for (const auto& c : columns)
    if (c == name) return true;
  return false;
}

CsvTable read_csv_table(const std::string& path) {
  std::ifstream f = open_input(path);
  CsvTable t;
  t.path = path;
  std::string line;
  std::size_t n = 0;
  while (std::getline(f, line)) {
    ++n;
    const std::string s = trim(line);
    if (s.empty()) continue;
    if (s[0] == '#') {
      const std::size_t colon = s.find(':');
      if (colon != std::string::npos) t.meta[trim(std::string_view(s).substr(1, colon - 1))] = trim(std::string_view(s).substr(colon + 1));
      continue;
    }
    const auto fields = split_commas(s);
    if (t.columns.empty()) {
      t.columns = fields;
      continue;
    }
    if (fields.size() != t.columns.size())
      bad_line(path, n, std::to_string(fields.size()) + " fields for " + std::to_string(t.columns.size()) + " columns");
    std::vector<double> row;
    for (const auto& x : fields) {
      double v;
      if (!parse_double(x, v)) bad_line(path, n, "'" + x + "' is not a number");
      row.push_back(v);
    }
    t.rows.push_back(std::move(row));
  }
  if (t.columns.empty()) core::fail(ErrorCode::kInvalidArgument, path + ": no column header line");
  if (t.rows.empty()) core::fail(ErrorCode::kInvalidArgument, path + ": no data rows");
  return t;
}

void write_model_csv(const std::string& path, const ProfileModel& m, const Metadata& meta, bool overwrite) {
  write_atomic(path, overwrite, [&](std::ostream& f) {
    f << "# anacal profile forward model v1\n";
    f << "# model bin b = sum_k weight_k g_t(theta_k) over its rows (weights sum to 1 per bin)\n";
    write_meta(f, meta);
    f << "# model_kind: " << m.kind() << '\n';
    std::vector<double> lo, hi;
    for (std::size_t b = 0; b < m.num_bins(); ++b) lo.push_back(m.theta_lo(b)), hi.push_back(m.theta_hi(b));
    f << "# theta_lo: " << join(lo) << '\n';
    f << "# theta_hi: " << join(hi) << '\n';
    f << "bin,theta,weight\n";
    for (std::size_t b = 0; b < m.num_bins(); ++b)
      for (const ModelNode& n : m.nodes(b)) f << b << ',' << num(n.theta) << ',' << num(n.weight) << '\n';
  });
}

ProfileModel read_model_csv(const std::string& path) {
  const CsvTable t = read_csv_table(path);
  if (!t.meta.count("theta_lo") || !t.meta.count("theta_hi"))
    core::fail(ErrorCode::kInvalidArgument, path + ": a model file needs '# theta_lo:' and '# theta_hi:' lines");
  const auto lo = parse_list(path, "theta_lo", t.meta.at("theta_lo"));
  const auto hi = parse_list(path, "theta_hi", t.meta.at("theta_hi"));
  if (lo.size() != hi.size()) core::fail(ErrorCode::kInvalidArgument, path + ": theta_lo and theta_hi differ in length");
  const auto bin = t.column("bin"), theta = t.column("theta"), weight = t.column("weight");
  std::vector<std::vector<ModelNode>> nodes(lo.size());
  for (std::size_t i = 0; i < bin.size(); ++i) {
    if (!(bin[i] >= 0) || bin[i] != std::floor(bin[i]) || bin[i] >= static_cast<double>(lo.size()))
      core::fail(ErrorCode::kInvalidArgument, path + ": row " + std::to_string(i) + " has bin " + num(bin[i]) +
                                                  " outside 0.." + std::to_string(lo.size() - 1));
    nodes[static_cast<std::size_t>(bin[i])].push_back({theta[i], weight[i]});
  }
  const auto kind = t.meta.count("model_kind") ? t.meta.at("model_kind") : std::string("nodes");
  return ProfileModel::from_nodes(lo, hi, nodes, kind);
}

void write_sums_file(const std::string& path, const std::vector<ProfileSums>& units, const std::vector<std::string>& names,
                     const Metadata& meta, bool overwrite) {
  if (units.empty() || units.size() != names.size())
    core::fail(ErrorCode::kInvalidArgument, path + ": sums need one name per unit and at least one unit");
  const ProfileSums& first = units.front();
  for (const ProfileSums& u : units)
    if (!(u.bins() == first.bins()) || !(u.grid().options() == first.grid().options()))
      core::fail(ErrorCode::kInvalidArgument, path + ": all units of a sums file need the same bins and model grid");
  write_atomic(path, overwrite, [&](std::ostream& f) {
    f << "# anacal profile sums v1\n";
    write_meta(f, meta);
    f << "# edges_arcsec: " << join(first.bins().edges()) << '\n';
    f << "# nodes_per_subbin: " << first.grid().options().nodes_per_subbin << '\n';
    f << "# max_subbin_ratio: " << num(first.grid().options().max_subbin_ratio) << '\n';
    for (std::size_t u = 0; u < units.size(); ++u) {
      if (names[u].find_first_of(",\n") != std::string::npos)
        core::fail(ErrorCode::kInvalidArgument, path + ": unit name '" + names[u] + "' has a comma or newline");
      const ProfileSums& s = units[u];
      f << "unit," << u << ',' << names[u] << "\noutside," << u << ',' << s.outside() << '\n';
      for (std::size_t b = 0; b < s.size(); ++b) {
        const BinSums& t = s.bin(b);
        f << "bin," << u << ',' << b << ',' << t.count;
        for (const ExactSum* x : {&t.w, &t.e_t, &t.e_x, &t.r_t, &t.r_x, &t.e_t2, &t.e_x2, &t.theta, &t.r_t_theta})
          f << ',' << x->to_hex();
        f << '\n';
      }
      f << "model," << u;
      for (const ExactSum& w : s.model_weights()) f << ',' << w.to_hex();
      f << '\n';
    }
  });
}

SumsFile read_sums_file(const std::string& path) {
  std::ifstream f = open_input(path);
  SumsFile out;
  std::string line;
  std::size_t n = 0;
  std::optional<ProfileSums> proto;
  auto make_proto = [&]() -> const ProfileSums& {
    if (!proto) {
      for (const char* key : {"edges_arcsec", "nodes_per_subbin", "max_subbin_ratio"})
        if (!out.meta.count(key)) core::fail(ErrorCode::kInvalidArgument, path + ": no '# " + std::string(key) + ":' line");
      ModelGridOptions grid;
      const auto nodes = parse_list(path, "nodes_per_subbin", out.meta.at("nodes_per_subbin"));
      const auto ratio = parse_list(path, "max_subbin_ratio", out.meta.at("max_subbin_ratio"));
      if (nodes.size() != 1 || ratio.size() != 1) core::fail(ErrorCode::kInvalidArgument, path + ": bad model grid lines");
      grid.nodes_per_subbin = static_cast<int>(nodes[0]);
      grid.max_subbin_ratio = ratio[0];
      proto.emplace(RadialBins(parse_list(path, "edges_arcsec", out.meta.at("edges_arcsec"))), grid);
    }
    return *proto;
  };
  auto unit_index = [&](const std::string& text) {
    double v;
    if (!parse_double(text, v) || v != std::floor(v) || v < 0 || v >= static_cast<double>(out.units.size()))
      bad_line(path, n, "unit '" + text + "' is not a unit declared before");
    return static_cast<std::size_t>(v);
  };
  while (std::getline(f, line)) {
    ++n;
    const std::string s = trim(line);
    if (s.empty()) continue;
    if (s[0] == '#') {
      const std::size_t colon = s.find(':');
      if (colon != std::string::npos) out.meta[trim(std::string_view(s).substr(1, colon - 1))] = trim(std::string_view(s).substr(colon + 1));
      continue;
    }
    const auto fields = split_commas(s);
    const std::string& kind = fields[0];
    if (kind == "unit" && fields.size() == 3) {
      if (fields[1] != std::to_string(out.units.size())) bad_line(path, n, "units must be numbered 0, 1, ... in order");
      out.units.push_back(make_proto());
      out.names.push_back(fields[2]);
    } else if (kind == "outside" && fields.size() == 3) {
      double v;
      if (!parse_double(fields[2], v)) bad_line(path, n, "bad count");
      out.units[unit_index(fields[1])].set_outside(static_cast<std::int64_t>(v));
    } else if (kind == "bin" && fields.size() == 13) {
      ProfileSums& u = out.units[unit_index(fields[1])];
      double b, c;
      if (!parse_double(fields[2], b) || b < 0 || b >= static_cast<double>(u.size()) || b != std::floor(b))
        bad_line(path, n, "bin '" + fields[2] + "' out of range");
      if (!parse_double(fields[3], c) || c < 0 || c != std::floor(c)) bad_line(path, n, "bad count '" + fields[3] + "'");
      BinSums& t = u.mutable_bin(static_cast<std::size_t>(b));
      t.count = static_cast<std::int64_t>(c);
      ExactSum* dst[] = {&t.w, &t.e_t, &t.e_x, &t.r_t, &t.r_x, &t.e_t2, &t.e_x2, &t.theta, &t.r_t_theta};
      try {
        for (std::size_t i = 0; i < 9; ++i) *dst[i] = ExactSum::from_hex(fields[4 + i]);
      } catch (const core::Error& e) {
        bad_line(path, n, e.what());
      }
    } else if (kind == "model" && fields.size() >= 2) {
      ProfileSums& u = out.units[unit_index(fields[1])];
      auto& w = u.mutable_model_weights();
      if (fields.size() != w.size() + 2)
        bad_line(path, n, std::to_string(fields.size() - 2) + " model weights for " + std::to_string(w.size()) + " nodes");
      try {
        for (std::size_t k = 0; k < w.size(); ++k) w[k] = ExactSum::from_hex(fields[2 + k]);
      } catch (const core::Error& e) {
        bad_line(path, n, e.what());
      }
    } else {
      bad_line(path, n, "unknown or malformed record '" + kind + "'");
    }
  }
  if (out.units.empty()) core::fail(ErrorCode::kInvalidArgument, path + ": no units");
  return out;
}

std::string covariance_csv_text(const Covariance& cov, const Metadata& meta, const std::string& path) {
  const std::string who = path.empty() ? "covariance" : path;
  if (cov.values.size() != cov.n * cov.n || cov.n == 0)
    core::fail(ErrorCode::kInvalidArgument, who + ": a covariance needs N*N values (N >= 1)");
  for (double v : cov.values)
    if (!std::isfinite(v)) core::fail(ErrorCode::kInvalidArgument, who + ": the covariance has a non-finite value");
  std::ostringstream f;
  f << "# covariance of g_t, " << cov.n << " x " << cov.n << ", row = bin\n";
  write_meta(f, meta);
  for (std::size_t i = 0; i < cov.n; ++i) {
    for (std::size_t j = 0; j < cov.n; ++j) f << (j ? "," : "") << num(cov(i, j));
    f << '\n';
  }
  return f.str();
}

void write_covariance_csv(const std::string& path, const Covariance& cov, const Metadata& meta, bool overwrite) {
  const std::string text = covariance_csv_text(cov, meta, path);
  write_atomic(path, overwrite, [&](std::ostream& f) { f << text; });
}

Covariance read_covariance_csv(const std::string& path, std::size_t expected_n) {
  std::ifstream f = open_input(path);
  Covariance c;
  std::string line;
  std::size_t n = 0, rows = 0;
  while (std::getline(f, line)) {
    ++n;
    const std::string s = trim(line);
    if (s.empty()) continue;
    if (s[0] == '#') {  // `# key: value` lines of the header; the title line has no colon
      const auto colon = s.find(':');
      if (colon != std::string::npos && rows == 0)
        c.meta.emplace_back(trim(std::string_view(s).substr(1, colon - 1)), trim(std::string_view(s).substr(colon + 1)));
      continue;
    }
    const auto fields = split_commas(s);
    if (rows == 0) c.n = fields.size();
    if (fields.size() != c.n)
      bad_line(path, n, std::to_string(fields.size()) + " values in a row of a " + std::to_string(c.n) +
                            "-column covariance (the covariance must be square)");
    for (const auto& x : fields) {
      double v;
      if (!parse_double(x, v)) bad_line(path, n, "'" + x + "' is not a number");
      if (!std::isfinite(v)) bad_line(path, n, "'" + x + "' is not finite");
      c.values.push_back(v);
    }
    ++rows;
  }
  if (f.bad()) core::fail(ErrorCode::kDataLoss, path + ": read error");
  if (rows == 0) core::fail(ErrorCode::kInvalidArgument, path + ": no covariance rows");
  if (rows != c.n)
    core::fail(ErrorCode::kInvalidArgument, path + ": the covariance is " + std::to_string(rows) + " x " +
                                                std::to_string(c.n) + ", not square");
  if (expected_n && c.n != expected_n)
    core::fail(ErrorCode::kInvalidArgument, path + ": the covariance has " + std::to_string(c.n) + " rows, the profile has " +
                                                std::to_string(expected_n) + " bins");
  return c;
}

}  // namespace anacal::analysis
