// ECSV 1.0 (astropy's "Enhanced CSV"): a YAML header in '#' lines, then space-delimited rows.
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "anacal/core/error.h"
#include "anacal/io/atomic_file.h"
#include "anacal/io/table.h"
#include "fits_handle.h"
#include "table_util.h"

namespace anacal::io {
namespace {

using core::ErrorCode;

// YAML single-quoted scalar: safe for any printable text (colons, commas, '#', quotes).
std::string yaml_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    out.push_back(c);
    if (c == '\'') out.push_back('\'');
  }
  return out + "'";
}

// A YAML 1.1 float (PyYAML needs a '.' in the mantissa and a signed exponent to read a float).
std::string yaml_double(double v) {
  if (std::isnan(v)) return ".nan";
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  // Shortest form that round-trips, else %.17g.
  for (int p = 1; p <= 17; ++p) {
    char trial[40];
    std::snprintf(trial, sizeof trial, "%.*g", p, v);
    if (std::strtod(trial, nullptr) == v) {
      std::memcpy(buf, trial, sizeof trial);
      break;
    }
  }
  std::string s = buf;
  const auto e = s.find('e');
  std::string mant = s.substr(0, e), exp = e == std::string::npos ? "" : s.substr(e);
  if (mant.find('.') == std::string::npos) mant += ".0";
  return mant + exp;
}

std::string yaml_value(const HeaderValue& v) {
  if (const auto* b = std::get_if<bool>(&v)) return *b ? "true" : "false";
  if (const auto* i = std::get_if<std::int64_t>(&v)) return std::to_string(*i);
  if (const auto* d = std::get_if<double>(&v)) return yaml_double(*d);
  return yaml_quote(std::get<std::string>(v));
}

const char* datatype_name(const ColumnData& d) {
  switch (d.index()) {
    case 0: return "float64";
    case 1: return "float32";
    case 2: return "int32";
    case 3: return "int64";
    default: return "bool";
  }
}

// Buffers the text and writes it to `f` in blocks; with no file it keeps all of it (ecsv_bytes).
class Sink {
 public:
  explicit Sink(std::FILE* f) : f_(f) {}
  void put(std::string_view s) {
    if (buf_.size() + s.size() > kFlush) flush();
    buf_.append(s);
  }
  void put(char c) {
    if (buf_.size() + 1 > kFlush) flush();
    buf_.push_back(c);
  }
  bool flush() {
    if (!f_) return ok_;
    if (!buf_.empty() && std::fwrite(buf_.data(), 1, buf_.size(), f_) != buf_.size()) ok_ = false;
    buf_.clear();
    return ok_;
  }
  std::string take() { return std::move(buf_); }

 private:
  static constexpr std::size_t kFlush = 1 << 16;
  std::FILE* f_;
  std::string buf_;
  bool ok_ = true;
};

void put_number(Sink& out, double v, int digits) {
  char buf[48];
  if (std::isnan(v)) return out.put("nan");
  if (std::isinf(v)) return out.put(v > 0 ? "inf" : "-inf");
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, digits);
  out.put(std::string_view(buf, static_cast<std::size_t>(r.ptr - buf)));
}

void write_body(Sink& out, const Table& table, const Header& h) {
  out.put("# %ECSV 1.0\n# ---\n# datatype:\n");
  for (const auto& c : table.columns()) {
    std::string line = "# - {name: " + c.name;
    if (!c.unit.empty()) line += ", unit: " + yaml_quote(c.unit);
    line += ", datatype: ";
    line += datatype_name(c.data);
    if (!c.description.empty()) line += ", description: " + yaml_quote(c.description);
    out.put(line + "}\n");
  }
  {
    out.put("# meta: !!omap\n");
    for (const auto& card : h.cards()) out.put("# - {" + yaml_quote(card.key) + ": " + yaml_value(card.value) + "}\n");
    for (const auto& [key, list] : {std::pair{"HISTORY", &h.history()}, std::pair{"COMMENT", &h.comments()}}) {
      if (list->empty()) continue;
      std::string line = std::string("# - ") + key + ": [";
      for (std::size_t i = 0; i < list->size(); ++i) line += (i ? ", " : "") + yaml_quote((*list)[i]);
      out.put(line + "]\n");
    }
  }
  out.put("# schema: astropy-2.0\n");
  for (std::size_t i = 0; i < table.columns().size(); ++i) {
    if (i) out.put(' ');
    out.put(table.columns()[i].name);
  }
  out.put('\n');

  const std::size_t rows = table.num_rows();
  char buf[32];
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t i = 0; i < table.columns().size(); ++i) {
      if (i) out.put(' ');
      std::visit(
          [&](const auto& v) {
            using T = typename std::decay_t<decltype(v)>::value_type;
            if constexpr (std::is_same_v<T, bool>) {
              out.put(v[r] ? "True" : "False");
            } else if constexpr (std::is_same_v<T, double>) {
              put_number(out, v[r], 17);
            } else if constexpr (std::is_same_v<T, float>) {
              put_number(out, static_cast<double>(v[r]), 9);
            } else {
              const auto res = std::to_chars(buf, buf + sizeof buf, v[r]);
              out.put(std::string_view(buf, static_cast<std::size_t>(res.ptr - buf)));
            }
          },
          table.columns()[i].data);
    }
    out.put('\n');
  }
}

// The checks before writing, and the meta cards (standard cards first).
Header checked_meta(const std::string& path, const Table& table) {
  detail::validate_for_writing(table, path);
  for (const auto& card : table.header().cards())
    if (const auto* d = std::get_if<double>(&card.value); d && !std::isfinite(*d))
      core::fail(ErrorCode::kInvalidArgument, path + ": header keyword " + card.key + " has a non-finite value");
  return detail::with_standard_cards(table.header());
}

}  // namespace

std::string ecsv_bytes(const Table& table, const std::string& name) {
  const Header meta = checked_meta(name, table);
  Sink out(nullptr);
  write_body(out, table, meta);
  return out.take();
}

void write_ecsv(const std::string& path, const Table& table, bool overwrite) {
  const Header meta = checked_meta(path, table);
  if (path == "-") {
    Sink out(stdout);
    write_body(out, table, meta);
    if (!out.flush() || std::fflush(stdout) != 0)
      core::fail(ErrorCode::kInternal, std::string("-: cannot write ECSV to stdout (") + std::strerror(errno) + ")");
    return;
  }
  AtomicOutput atomic(path, overwrite);
  const int fd = ::open(atomic.temp_path().c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0)
    core::fail(ErrorCode::kPermissionDenied, path + ": cannot create temporary file (" + std::strerror(errno) + ")");
  std::FILE* f = ::fdopen(fd, "w");
  if (!f) {
    ::close(fd);
    core::fail(ErrorCode::kInternal, path + ": fdopen failed");
  }
  bool ok = false;
  try {
    Sink out(f);
    write_body(out, table, meta);
    ok = out.flush();
  } catch (...) {
    std::fclose(f);
    throw;
  }
  const int err = errno;
  if (std::fclose(f) != 0 || !ok)
    core::fail(ErrorCode::kInternal, path + ": cannot write ECSV (" + std::strerror(err) + ")");
  atomic.commit();
}

}  // namespace anacal::io
