#include "anacal/render/catalog.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "anacal/core/error.h"
#include "anacal/io/table.h"

namespace anacal::render {
namespace {

using core::ErrorCode;

enum Field {
  kX, kY, kFluxDisk, kHlrDisk, kE1Disk, kE2Disk, kFluxBulge, kHlrBulge, kE1Bulge, kE2Bulge, kFluxPoint,
  kG1, kG2, kMu, kNumFields
};

double* field_ptr(GalaxySpec& g, int f) {
  double* p[kNumFields] = {&g.x,         &g.y,        &g.flux_disk,  &g.hlr_disk,  &g.e1_disk,
                           &g.e2_disk,   &g.flux_bulge, &g.hlr_bulge, &g.e1_bulge, &g.e2_bulge,
                           &g.flux_point, &g.g1,      &g.g2,         &g.mu};
  return p[f];
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    out.push_back(trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

[[noreturn]] void bad(const std::string& where, const std::string& what) {
  core::fail(ErrorCode::kInvalidArgument, where + ": " + what);
}

// Column index per field (-1 if absent) from the file's names; fills ignored/defaulted.
// The index of the truth catalogues' `drawn` column, -1 if absent.
int drawn_column(const std::vector<std::string>& names) {
  for (std::size_t c = 0; c < names.size(); ++c)
    if (lower(names[c]) == "drawn") return static_cast<int>(c);
  return -1;
}

std::vector<int> map_columns(const std::vector<std::string>& names, const std::string& file, GalaxyCatalog& cat) {
  const auto& known = galaxy_catalog_columns();
  std::vector<int> index(kNumFields, -1);
  std::vector<std::string> seen;
  for (std::size_t c = 0; c < names.size(); ++c) {
    const std::string name = lower(names[c]);
    if (name.empty()) bad(file, "column " + std::to_string(c + 1) + " of the header has no name");
    if (std::find(seen.begin(), seen.end(), name) != seen.end()) bad(file, "duplicate column '" + names[c] + "'");
    seen.push_back(name);
    const auto it = std::find(known.begin(), known.end(), name);
    if (name == "drawn") continue;  // a control column, see read loops
    if (it == known.end()) {
      cat.ignored_columns.push_back(names[c]);
      continue;
    }
    index[static_cast<std::size_t>(it - known.begin())] = static_cast<int>(c);
  }
  for (int f : {kX, kY})
    if (index[f] < 0) bad(file, "required column '" + known[f] + "' is missing (columns: x, y, then optional " + "flux_disk, hlr_disk, ...)");
  for (int f = 0; f < kNumFields; ++f)
    if (index[f] < 0) cat.defaulted_columns.push_back(known[f]);
  return index;
}

double parse_number(std::string_view text, const std::string& where, const std::string& column) {
  if (text.empty()) bad(where, "column '" + column + "' is empty");
  if (text.front() == '+') text.remove_prefix(1);
  double v = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec == std::errc::result_out_of_range) bad(where, "column '" + column + "': '" + std::string(text) + "' is out of range");
  if (ec != std::errc() || ptr != text.data() + text.size()) {
    bad(where, "column '" + column + "': cannot parse '" + std::string(text) + "' as a number");
  }
  return v;
}

bool ends_with(const std::string& s, std::string_view suffix) {
  return s.size() >= suffix.size() && lower(s.substr(s.size() - suffix.size())) == suffix;
}

GalaxyCatalog read_fits(const std::string& path) {
  const io::Table table = io::read_fits_table(path);
  GalaxyCatalog cat;
  cat.format = "fits";
  std::vector<std::string> names;
  for (const auto& c : table.columns()) names.push_back(c.name);
  const std::vector<int> index = map_columns(names, path, cat);
  const std::size_t rows = table.num_rows();
  std::vector<GalaxySpec> all(rows);
  for (int f = 0; f < kNumFields; ++f) {
    if (index[f] < 0) continue;
    const std::vector<double> values = table.as_double(names[static_cast<std::size_t>(index[f])]);
    for (std::size_t r = 0; r < rows; ++r) *field_ptr(all[r], f) = values[r];
  }
  const int drawn = drawn_column(names);
  const std::vector<double> drawn_values =
      drawn >= 0 ? table.as_double(names[static_cast<std::size_t>(drawn)]) : std::vector<double>(rows, 1.0);
  for (std::size_t r = 0; r < rows; ++r) {
    if (drawn_values[r] == 0) {
      ++cat.skipped_undrawn;
      continue;
    }
    validate(all[r], path + " row " + std::to_string(r + 1));
    cat.galaxies.push_back(all[r]);
  }
  return cat;
}

}  // namespace

const std::vector<std::string>& galaxy_catalog_columns() {
  static const std::vector<std::string> names{"x",          "y",         "flux_disk", "hlr_disk",   "e1_disk",
                                              "e2_disk",    "flux_bulge", "hlr_bulge", "e1_bulge",  "e2_bulge",
                                              "flux_point", "g1",        "g2",        "mu"};
  return names;
}

GalaxyCatalog parse_galaxy_csv(std::string_view text, const std::string& name) {
  GalaxyCatalog cat;
  cat.format = "csv";
  std::vector<int> index;
  int drawn = -1;
  std::size_t columns = 0;
  std::size_t line_no = 0, pos = 0;
  bool header = false;
  while (pos <= text.size()) {
    const std::size_t eol = text.find('\n', pos);
    std::string_view line = text.substr(pos, eol == std::string_view::npos ? std::string_view::npos : eol - pos);
    pos = eol == std::string_view::npos ? text.size() + 1 : eol + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const std::string_view content = trim(line);
    if (content.empty() || content.front() == '#') continue;
    const std::vector<std::string_view> fields = split(content);
    if (!header) {
      std::vector<std::string> names(fields.begin(), fields.end());
      index = map_columns(names, name, cat);
      drawn = drawn_column(names);
      columns = fields.size();
      header = true;
      continue;
    }
    const std::string where = name + " line " + std::to_string(line_no);
    if (fields.size() != columns) {
      bad(where, "has " + std::to_string(fields.size()) + " fields, the header has " + std::to_string(columns));
    }
    if (drawn >= 0 && parse_number(fields[static_cast<std::size_t>(drawn)], where, "drawn") == 0) {
      ++cat.skipped_undrawn;
      continue;
    }
    GalaxySpec g;
    const auto& known = galaxy_catalog_columns();
    for (int f = 0; f < kNumFields; ++f)
      if (index[f] >= 0) *field_ptr(g, f) = parse_number(fields[static_cast<std::size_t>(index[f])], where, known[f]);
    validate(g, where);
    cat.galaxies.push_back(g);
  }
  if (!header) bad(name, "no header line (expected column names such as x,y,flux_disk,hlr_disk,...)");
  return cat;
}

GalaxyCatalog read_galaxy_catalog(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) core::fail(ErrorCode::kNotFound, path + ": cannot open the catalogue (missing or unreadable)");
  char head[9] = {};
  in.read(head, 9);
  const bool fits_magic = in.gcount() == 9 && std::string_view(head, 9) == "SIMPLE  =";
  if (fits_magic || ends_with(path, ".fits") || ends_with(path, ".fit") || ends_with(path, ".fts") ||
      ends_with(path, ".fits.gz") || ends_with(path, ".fit.gz")) {
    return read_fits(path);
  }
  in.clear();
  in.seekg(0);
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) core::fail(ErrorCode::kDataLoss, path + ": read error");
  return parse_galaxy_csv(text.str(), path);
}

}  // namespace anacal::render
