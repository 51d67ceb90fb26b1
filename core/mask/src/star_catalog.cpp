// Reading a bright-star catalogue (x, y, r in pixels) from a FITS table or a CSV / ECSV text file.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>

#include "anacal/core/error.h"
#include "anacal/core/input_file.h"
#include "anacal/io/table.h"
#include "anacal/mask/mask.h"

namespace anacal::mask {
namespace {

using core::ErrorCode;

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

const io::Column* column_named(const io::Table& table, const std::string& name) {
  for (const io::Column& c : table.columns())
    if (lower(c.name) == name) return &c;
  return nullptr;
}

bool has_star_columns(const io::Table& table) {
  return column_named(table, "x") && column_named(table, "y") && column_named(table, "r");
}

std::string column_list(const io::Table& table) {
  std::string s;
  for (const io::Column& c : table.columns()) s += (s.empty() ? "" : ", ") + c.name;
  return s.empty() ? "no columns" : "columns " + s;
}

std::vector<BrightStar> stars_of(const io::Table& table, const std::string& path) {
  const auto x = table.as_double(column_named(table, "x")->name);
  const auto y = table.as_double(column_named(table, "y")->name);
  const auto r = table.as_double(column_named(table, "r")->name);
  std::vector<BrightStar> stars(x.size());
  for (std::size_t k = 0; k < x.size(); ++k) {
    if (!std::isfinite(x[k]) || !std::isfinite(y[k]))
      core::fail(ErrorCode::kInvalidArgument, path + ": star " + std::to_string(k) + " has a non-finite x or y");
    stars[k] = {x[k], y[k], r[k]};
  }
  return stars;
}

// Comma-separated (CSV), or whitespace-separated when the header line has no comma (ECSV's default).
std::vector<std::string> split_csv(const std::string& line, bool commas) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream in(line);
  if (!commas) {
    while (in >> field) out.push_back(field.size() >= 2 && field.front() == '"' ? field.substr(1, field.size() - 2) : field);
    return out;
  }
  while (std::getline(in, field, ',')) {
    const auto b = field.find_first_not_of(" \t\r\"");
    const auto e = field.find_last_not_of(" \t\r\"");
    out.push_back(b == std::string::npos ? std::string() : field.substr(b, e - b + 1));
  }
  return out;
}

std::vector<BrightStar> read_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) core::fail(ErrorCode::kNotFound, path + ": the star catalogue cannot be read");
  std::string line;
  std::vector<std::string> names;
  bool commas = true;
  std::size_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[line.find_first_not_of(" \t")] == '#') continue;
    commas = line.find(',') != std::string::npos;
    names = split_csv(line, commas);
    break;
  }
  int ix = -1, iy = -1, ir = -1;
  for (std::size_t k = 0; k < names.size(); ++k) {
    const std::string n = lower(names[k]);
    if (n == "x") ix = static_cast<int>(k);
    if (n == "y") iy = static_cast<int>(k);
    if (n == "r") ir = static_cast<int>(k);
  }
  if (ix < 0 || iy < 0 || ir < 0) {
    std::string have;
    for (const auto& n : names) have += (have.empty() ? "" : ", ") + n;
    core::fail(ErrorCode::kInvalidArgument, path + ": a star catalogue needs columns x, y, r (pixels); the CSV header has " +
                                                (have.empty() ? std::string("nothing") : have));
  }
  std::vector<BrightStar> stars;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[line.find_first_not_of(" \t")] == '#') continue;
    const auto f = split_csv(line, commas);
    auto number = [&](int col) {
      if (col >= static_cast<int>(f.size()))
        core::fail(ErrorCode::kInvalidArgument, path + ":" + std::to_string(line_no) + ": too few fields");
      try {
        std::size_t used = 0;
        const double v = std::stod(f[static_cast<std::size_t>(col)], &used);
        if (used == f[static_cast<std::size_t>(col)].size()) return v;
      } catch (const std::exception&) {
      }
      core::fail(ErrorCode::kInvalidArgument, path + ":" + std::to_string(line_no) + ": '" + f[static_cast<std::size_t>(col)] +
                                                  "' is not a number");
    };
    BrightStar s{number(ix), number(iy), number(ir)};
    if (!std::isfinite(s.x) || !std::isfinite(s.y))
      core::fail(ErrorCode::kInvalidArgument, path + ":" + std::to_string(line_no) + ": a non-finite x or y");
    stars.push_back(s);
  }
  return stars;
}

}  // namespace

std::vector<BrightStar> read_star_catalog(const std::string& path) {
  bool fits = false;
  {
    core::InputFile file(path, "star catalogue");  // a regular file: a FIFO would block the read
    fits = file.starts_with("SIMPLE  =");
  }
  if (!fits) return read_csv(path);
  // The HDU named STARS, else the first table HDU with x, y and r.
  try {
    const io::Table t = io::read_fits_table(path, io::HduSelector::name("STARS"));
    if (!has_star_columns(t))
      core::fail(ErrorCode::kInvalidArgument,
                 path + ": a star catalogue needs columns x, y, r (pixels); HDU STARS has " + column_list(t));
    return stars_of(t, path);
  } catch (const core::Error& e) {
    if (e.code() != ErrorCode::kNotFound) throw;
  }
  std::string seen;
  for (int hdu = 1;; ++hdu) {
    io::Table t;
    try {
      t = io::read_fits_table(path, io::HduSelector::index(hdu));
    } catch (const core::Error& e) {
      if (e.code() == ErrorCode::kNotFound) break;               // past the last HDU
      if (e.code() == ErrorCode::kFailedPrecondition) continue;  // an image HDU
      throw;
    }
    if (has_star_columns(t)) return stars_of(t, path);
    seen += "; HDU " + std::to_string(hdu) + ": " + column_list(t);
  }
  core::fail(ErrorCode::kInvalidArgument, path + ": a star catalogue needs a table with columns x, y, r (pixels)" +
                                              (seen.empty() ? std::string(": the file has no table HDU") : seen));
}

}  // namespace anacal::mask
