// Reading ECSV catalogues (the files write_ecsv writes, and astropy's numeric/bool tables), and
// the one catalogue reader that tells FITS from ECSV by the first bytes.
#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "anacal/core/error.h"
#include "anacal/core/input_file.h"
#include "anacal/io/fits_image.h"
#include "anacal/io/table.h"

namespace anacal::io {
namespace {

using core::ErrorCode;

[[noreturn]] void bad(const std::string& path, const std::string& why) {
  core::fail(ErrorCode::kInvalidArgument, path + ": " + why);
}

std::string read_all(const std::string& path) {
  core::InputFile file(path, "catalogue");
  return file.read_rest();
}

enum class Kind { kDouble, kFloat, kInt32, kInt64, kBool };

Kind kind_of(const std::string& path, const std::string& column, const std::string& datatype) {
  if (datatype == "float64") return Kind::kDouble;
  if (datatype == "float32" || datatype == "float16") return Kind::kFloat;
  if (datatype == "int8" || datatype == "int16" || datatype == "int32" || datatype == "uint8" || datatype == "uint16")
    return Kind::kInt32;
  if (datatype == "int64" || datatype == "uint32" || datatype == "uint64") return Kind::kInt64;
  if (datatype == "bool") return Kind::kBool;
  bad(path, "column '" + column + "' has datatype '" + datatype +
                "' (supported: float64, float32, integers and bool; strings are not catalogue columns)");
}

// A header value as FITS would type it: quoted = string; else integer, float, bool or text.
HeaderValue header_value(const YAML::Node& node) {
  const std::string& s = node.Scalar();
  if (node.Tag() != "!") {
    std::int64_t i = 0;
    if (auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), i); ec == std::errc() && p == s.data() + s.size() && !s.empty())
      return i;
    double d = 0;
    if (YAML::convert<double>::decode(node, d)) return d;
    bool b = false;
    if (YAML::convert<bool>::decode(node, b)) return b;
  }
  return s;
}

void add_meta_entry(Header& h, const std::string& key, const YAML::Node& value) {
  const bool commentary = key == "HISTORY" || key == "COMMENT" || key == "history" || key == "comments";
  auto add_text = [&](const std::string& text) {
    key == "HISTORY" || key == "history" ? h.add_history(text) : h.add_comment(text);
  };
  if (commentary) {
    if (value.IsScalar()) add_text(value.Scalar());
    if (value.IsSequence())
      for (const auto& v : value)
        if (v.IsScalar()) add_text(v.Scalar());
  } else if (value.IsScalar() && key.find_first_not_of(' ') != std::string::npos) {
    h.set(key, header_value(value));
  }  // nested meta (astropy's own, e.g. __serialized_columns__) has no FITS card: skipped
}

bool parse_field(std::string_view s, Kind kind, double& d, float& f, std::int64_t& i, bool& b) {
  const char* first = s.data();
  const char* last = s.data() + s.size();
  if (s.empty()) return false;
  if (s == "\"\"" && kind != Kind::kDouble && kind != Kind::kFloat) return false;
  if (kind == Kind::kBool) {
    if (s == "True" || s == "true" || s == "1") return b = true, true;
    if (s == "False" || s == "false" || s == "0") return b = false, true;
    return false;
  }
  if (kind == Kind::kInt32 || kind == Kind::kInt64) {
    if (*first == '+') ++first;
    const auto [p, ec] = std::from_chars(first, last, i);
    return ec == std::errc() && p == last;
  }
  // "" is astropy's masked (missing) value: NaN for floats; integers and booleans have none.
  if (s == "nan" || s == "NaN" || s == "-nan" || s == "\"\"") {
    d = std::numeric_limits<double>::quiet_NaN();
    f = std::numeric_limits<float>::quiet_NaN();
    return true;
  }
  if (*first == '+') ++first;
  // from_chars reads "inf" / "-inf" too; float32 parsed as float (one correct rounding).
  if (kind == Kind::kFloat) {
    const auto [p, ec] = std::from_chars(first, last, f);
    return ec == std::errc() && p == last;
  }
  const auto [p, ec] = std::from_chars(first, last, d);
  return ec == std::errc() && p == last;
}

}  // namespace

Table read_ecsv(const std::string& path) {
  const std::string text = read_all(path);
  std::size_t pos = 0, line_number = 0;
  auto next_line = [&](std::string_view& line) {
    if (pos >= text.size()) return false;
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    line = std::string_view(text).substr(pos, end - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos = end + 1;
    ++line_number;
    return true;
  };
  std::string_view line;
  if (!next_line(line) || line.rfind("# %ECSV ", 0) != 0) bad(path, "not an ECSV file (no '# %ECSV' first line)");
  std::string yaml;
  std::string_view header_line;
  bool have_header_line = false;
  while (next_line(line)) {
    if (!line.empty() && line.front() == '#') {
      std::string_view body = line.substr(1);
      if (!body.empty() && body.front() == ' ') body.remove_prefix(1);
      if (body == "---") continue;
      yaml.append(body).push_back('\n');
      continue;
    }
    if (line.find_first_not_of(" \t") == std::string_view::npos) continue;
    header_line = line;
    have_header_line = true;
    break;
  }
  YAML::Node doc;
  try {
    doc = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    bad(path, std::string("the ECSV header is not valid YAML (") + e.what() + ")");
  }
  if (!doc.IsMap() || !doc["datatype"] || !doc["datatype"].IsSequence())
    bad(path, "the ECSV header has no 'datatype' list of columns");
  char delimiter = ' ';
  if (doc["delimiter"] && doc["delimiter"].IsScalar()) {
    const std::string d = doc["delimiter"].Scalar();
    if (d != " " && d != ",") bad(path, "ECSV delimiter '" + d + "' (supported: space or comma)");
    delimiter = d[0];
  }

  struct Spec {
    std::string name, unit, description;
    Kind kind;
  };
  std::vector<Spec> specs;
  for (const auto& c : doc["datatype"]) {
    if (!c.IsMap() || !c["name"] || !c["datatype"]) bad(path, "an ECSV column without a name or datatype");
    Spec s;
    s.name = c["name"].as<std::string>();
    if (c["subtype"]) bad(path, "column '" + s.name + "' is a multidimensional (subtype) column; not supported");
    s.kind = kind_of(path, s.name, c["datatype"].as<std::string>());
    if (c["unit"]) s.unit = c["unit"].as<std::string>();
    if (c["description"]) s.description = c["description"].as<std::string>();
    specs.push_back(std::move(s));
  }
  if (specs.empty()) bad(path, "the ECSV header lists no columns");

  auto split = [&](std::string_view l) {
    std::vector<std::string_view> out;
    std::size_t i = 0;
    while (i <= l.size()) {
      if (delimiter == ' ') {
        while (i < l.size() && l[i] == ' ') ++i;
        if (i == l.size()) break;
      }
      std::size_t j = l.find(delimiter, i);
      if (j == std::string_view::npos) j = l.size();
      out.push_back(l.substr(i, j - i));
      i = j + 1;
    }
    return out;
  };
  if (!have_header_line) bad(path, "no column-name line after the ECSV header");
  {
    const auto names = split(header_line);
    bool same = names.size() == specs.size();
    for (std::size_t k = 0; same && k < names.size(); ++k) same = names[k] == specs[k].name;
    if (!same) bad(path, ":" + std::to_string(line_number) + ": the column-name line does not match the ECSV header's columns");
  }

  std::vector<std::vector<double>> dv(specs.size());
  std::vector<std::vector<float>> fv(specs.size());
  std::vector<std::vector<std::int64_t>> iv(specs.size());
  std::vector<std::vector<bool>> bv(specs.size());
  while (next_line(line)) {
    if (line.find_first_not_of(" \t") == std::string_view::npos) continue;
    if (line.front() == '#') continue;
    const auto fields = split(line);
    if (fields.size() != specs.size())
      bad(path + ":" + std::to_string(line_number),
          std::to_string(fields.size()) + " fields for " + std::to_string(specs.size()) + " columns");
    for (std::size_t k = 0; k < specs.size(); ++k) {
      double d = 0;
      float f = 0;
      std::int64_t i = 0;
      bool b = false;
      if (!parse_field(fields[k], specs[k].kind, d, f, i, b))
        bad(path + ":" + std::to_string(line_number),
            "column '" + specs[k].name + "': '" + std::string(fields[k]) + "' is not a valid value" +
                (fields[k].find('"') != std::string_view::npos ? " (quoted and masked values: only \"\" in float columns)" : ""));
      switch (specs[k].kind) {
        case Kind::kDouble: dv[k].push_back(d); break;
        case Kind::kFloat: fv[k].push_back(f); break;
        case Kind::kInt32:
          if (i < std::numeric_limits<std::int32_t>::min() || i > std::numeric_limits<std::int32_t>::max())
            bad(path + ":" + std::to_string(line_number), "column '" + specs[k].name + "': " + std::to_string(i) + " out of range");
          [[fallthrough]];
        case Kind::kInt64: iv[k].push_back(i); break;
        case Kind::kBool: bv[k].push_back(b); break;
      }
    }
  }

  Table table;
  for (std::size_t k = 0; k < specs.size(); ++k) {
    Spec& s = specs[k];
    switch (s.kind) {
      case Kind::kDouble: table.add(s.name, std::move(dv[k]), s.unit, s.description); break;
      case Kind::kFloat: table.add(s.name, std::move(fv[k]), s.unit, s.description); break;
      case Kind::kInt32: {
        std::vector<std::int32_t> v(iv[k].begin(), iv[k].end());
        table.add(s.name, std::move(v), s.unit, s.description);
        break;
      }
      case Kind::kInt64: table.add(s.name, std::move(iv[k]), s.unit, s.description); break;
      case Kind::kBool: table.add(s.name, std::move(bv[k]), s.unit, s.description); break;
    }
  }
  if (const YAML::Node meta = doc["meta"]) {
    if (meta.IsMap()) {
      for (const auto& kv : meta) add_meta_entry(table.header(), kv.first.as<std::string>(), kv.second);
    } else if (meta.IsSequence()) {
      for (const auto& entry : meta)
        if (entry.IsMap())
          for (const auto& kv : entry) add_meta_entry(table.header(), kv.first.as<std::string>(), kv.second);
    }
  }
  return table;
}

CatalogueFormat catalogue_format(const std::string& path) {
  const core::InputFile file(path, "catalogue");
  if (file.starts_with("SIMPLE  =") || file.starts_with("\x1f\x8b")) return CatalogueFormat::kFits;
  if (file.starts_with("# %ECSV")) return CatalogueFormat::kEcsv;
  core::fail(ErrorCode::kInvalidArgument,
             path + ": neither a FITS nor an ECSV catalogue (FITS starts with 'SIMPLE  =', ECSV with '# %ECSV')");
}

Table read_catalogue(const std::string& path) {
  return catalogue_format(path) == CatalogueFormat::kFits ? read_fits_table(path) : read_ecsv(path);
}

Header read_catalogue_header(const std::string& path) {
  if (catalogue_format(path) == CatalogueFormat::kEcsv) return read_ecsv(path).header();
  return read_header(path, HduSelector::index(1));  // measure's CATALOG table
}

}  // namespace anacal::io
