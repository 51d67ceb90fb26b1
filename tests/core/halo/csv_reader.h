#pragma once
// A minimal CSV reader for the reference tables (header line, numeric cells; '#' lines skipped).
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace anacal::halo::testing {

struct CsvTable {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  std::size_t index(const std::string& name) const {
    for (std::size_t i = 0; i < columns.size(); ++i)
      if (columns[i] == name) return i;
    throw std::runtime_error("column " + name + " not found");
  }
};

inline std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  return out;
}

// header = false: every non-comment line is data.
inline CsvTable read_csv(const std::string& path, bool header = true) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  CsvTable t;
  std::string line;
  bool first = header;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    if (first) {
      t.columns = split(line);
      first = false;
      continue;
    }
    std::vector<double> row;
    for (const std::string& c : split(line)) row.push_back(std::stod(c));
    t.rows.push_back(row);
  }
  return t;
}

inline std::string lensing_reference(const std::string& file) {
  return std::string(ANACAL_REFERENCE_DIR) + "/lensing/" + file;
}

}  // namespace anacal::halo::testing
