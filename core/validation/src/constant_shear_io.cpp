// Per-group results files: a short line format, exact sums as 32 hex digits, doubles with 17
// significant digits (they read back bit for bit), written to a temporary name and renamed.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "anacal/core/error.h"
#include "anacal/io/atomic_file.h"
#include "anacal/validation/constant_shear.h"

namespace anacal::validation {
namespace {

using core::ErrorCode;
constexpr const char* kMagic = "anacal-validation-constant-shear-group 1";

std::string exact(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

void put_sums(std::ostream& out, const char* name, const PairSums& s) {
  out << name;
  for (int i = 0; i < 2; ++i) out << ' ' << s.rows[i] << ' ' << s.w_positive[i];
  for (const auto* a : {&s.we1, &s.r11, &s.we2, &s.r22})
    for (int i = 0; i < 2; ++i) out << ' ' << (*a)[i].to_hex();
  out << '\n';
}

struct Reader {
  std::istringstream in;
  const std::string& source;
  int line = 0;
  Reader(std::string_view text, const std::string& src) : in(std::string(text)), source(src) {}

  [[noreturn]] void bad(const std::string& what) const {
    core::fail(ErrorCode::kDataLoss, source + ": line " + std::to_string(line) + ": " + what);
  }
  std::istringstream next(const std::string& keyword) {
    std::string text;
    if (!std::getline(in, text)) bad("ends early (expected '" + keyword + "')");
    ++line;
    std::istringstream fields(text);
    std::string word;
    fields >> word;
    if (word != keyword) bad("expected '" + keyword + "', found '" + word + "'");
    return fields;
  }
  template <class T>
  T get(std::istringstream& fields, const char* what) {
    std::string word;
    if (!(fields >> word)) bad(std::string("missing ") + what);
    try {
      std::size_t used = 0;
      T v;
      if constexpr (std::is_same_v<T, double>) v = std::stod(word, &used);
      else if constexpr (std::is_same_v<T, int>) v = std::stoi(word, &used);
      else v = static_cast<T>(std::stoll(word, &used));
      if (used != word.size()) throw std::invalid_argument(word);
      return v;
    } catch (const std::exception&) {
      bad(std::string("bad ") + what + " '" + word + "'");
    }
  }
  void get_sums(PairSums& s, const char* name) {
    auto f = next(name);
    for (int i = 0; i < 2; ++i) {
      s.rows[i] = get<std::int64_t>(f, "row count");
      s.w_positive[i] = get<std::int64_t>(f, "w > 0 count");
    }
    for (auto* a : {&s.we1, &s.r11, &s.we2, &s.r22})
      for (int i = 0; i < 2; ++i) {
        std::string hex;
        if (!(f >> hex)) bad("missing a sum");
        try {
          (*a)[i] = analysis::ExactSum::from_hex(hex);
        } catch (const core::Error&) {
          bad("bad exact sum '" + hex + "'");
        }
      }
  }
};

}  // namespace

std::string group_file_name(int group) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "group-%06d.txt", group);
  return buf;
}

std::string format_group(const GroupResult& r) {
  std::ostringstream out;
  out << kMagic << '\n'
      << "fingerprint " << r.fingerprint << '\n'
      << "group " << r.group << '\n'
      << "seconds " << exact(r.seconds) << '\n'
      << "entries " << r.entries.size() << '\n';
  for (const EntrySums& e : r.entries) {
    out << "entry " << to_string(e.key.population) << ' ' << exact(e.key.gamma) << ' ' << exact(e.key.kappa) << ' '
        << e.galaxies << '\n';
    put_sums(out, "forced", e.forced);
    put_sums(out, "detect", e.detect);
  }
  out << "end\n";
  return out.str();
}

GroupResult parse_group(std::string_view text, const std::string& source) {
  Reader rd(text, source);
  std::string first;
  if (!std::getline(rd.in, first) || first != kMagic) {
    rd.line = 1;
    rd.bad("not a constant-shear group file (expected '" + std::string(kMagic) + "')");
  }
  rd.line = 1;
  GroupResult r;
  {
    auto f = rd.next("fingerprint");
    if (!(f >> r.fingerprint) || r.fingerprint.size() != 64) rd.bad("bad fingerprint");
  }
  {
    auto f = rd.next("group");
    r.group = rd.get<int>(f, "group index");
  }
  {
    auto f = rd.next("seconds");
    r.seconds = rd.get<double>(f, "seconds");
  }
  auto f = rd.next("entries");
  const int n = rd.get<int>(f, "entry count");
  if (n < 0 || n > 100000) rd.bad("bad entry count");
  for (int i = 0; i < n; ++i) {
    EntrySums e;
    auto ef = rd.next("entry");
    std::string pop;
    ef >> pop;
    try {
      e.key.population = population_from_string(pop);
    } catch (const core::Error&) {
      rd.bad("unknown population '" + pop + "'");
    }
    e.key.gamma = rd.get<double>(ef, "gamma");
    e.key.kappa = rd.get<double>(ef, "kappa");
    e.galaxies = rd.get<std::int64_t>(ef, "galaxy count");
    rd.get_sums(e.forced, "forced");
    rd.get_sums(e.detect, "detect");
    r.entries.push_back(std::move(e));
  }
  rd.next("end");
  return r;
}

void write_group_file(const std::string& dir, const GroupResult& r) {
  const std::string path = (std::filesystem::path(dir) / group_file_name(r.group)).string();
  io::AtomicOutput out(path, true);
  {
    std::ofstream f(out.temp_path(), std::ios::binary);
    f << format_group(r);
    f.flush();
    if (!f) core::fail(ErrorCode::kPermissionDenied, path + ": cannot write the group results");
  }
  out.commit();
}

std::optional<GroupResult> read_group_file(const std::string& dir, int group) {
  const std::string path = (std::filesystem::path(dir) / group_file_name(group)).string();
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    if (!std::filesystem::exists(path)) return std::nullopt;
    core::fail(ErrorCode::kPermissionDenied, path + ": cannot read");
  }
  std::ostringstream text;
  text << f.rdbuf();
  GroupResult r = parse_group(text.str(), path);
  if (r.group != group) core::fail(ErrorCode::kDataLoss, path + ": holds group " + std::to_string(r.group));
  return r;
}

}  // namespace anacal::validation
