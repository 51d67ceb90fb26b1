#pragma once
// Reads the reference CSV files of tests/data/reference/lensing (plain comma-separated, one header
// line, no quoting) into rows addressable by column name. Shared by the cosmology and lensing tests.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace anacal::testing {

inline std::string lensing_reference(const std::string& file) {
  return std::string(ANACAL_REFERENCE_DIR) + "/lensing/" + file;
}

class CsvRow {
 public:
  CsvRow(const std::map<std::string, std::size_t>* index, std::vector<std::string> cells)
      : index_(index), cells_(std::move(cells)) {}
  const std::string& str(const std::string& column) const {
    const auto it = index_->find(column);
    if (it == index_->end()) throw std::runtime_error("reference CSV has no column " + column);
    return cells_.at(it->second);
  }
  double num(const std::string& column) const { return std::stod(str(column)); }

 private:
  const std::map<std::string, std::size_t>* index_;
  std::vector<std::string> cells_;
};

class CsvTable {
 public:
  explicit CsvTable(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot open reference file " + path);
    std::string line;
    std::getline(in, line);
    const std::vector<std::string> header = split(line);
    for (std::size_t i = 0; i < header.size(); ++i) index_[header[i]] = i;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#' || line == "\r") continue;
      rows_.emplace_back(&index_, split(line));
    }
  }
  CsvTable(const CsvTable&) = delete;  // rows point at index_
  const std::vector<CsvRow>& rows() const { return rows_; }

 private:
  static std::vector<std::string> split(std::string line) {
    if (!line.empty() && line.back() == '\r') line.pop_back();  // the files have CRLF endings
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    return cells;
  }
  std::map<std::string, std::size_t> index_;
  std::vector<CsvRow> rows_;
};

inline double rel_diff(double a, double b) { return std::abs(a - b) / std::abs(b); }

// Tracks the worst relative difference of a named comparison and prints it at the end, so the
// achieved accuracy is visible in the test log.
class WorstError {
 public:
  explicit WorstError(std::string what) : what_(std::move(what)) {}
  ~WorstError() { std::cout << "[ accuracy ] " << what_ << ": worst rel " << worst_ << " (" << where_ << ")\n"; }
  void add(double err, const std::string& where) {
    if (err > worst_) worst_ = err, where_ = where;
  }
  double worst() const { return worst_; }

 private:
  std::string what_, where_;
  double worst_ = 0;
};

}  // namespace anacal::testing
