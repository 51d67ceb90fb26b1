#include "anacal/io/table.h"

#include <algorithm>
#include <cctype>

#include "anacal/core/error.h"
#include "table_util.h"

namespace anacal::io {
namespace {

bool iequal(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::toupper(static_cast<unsigned char>(x)) == std::toupper(static_cast<unsigned char>(y));
         });
}

}  // namespace

std::size_t Column::size() const {
  return std::visit([](const auto& v) { return v.size(); }, data);
}

Column& Table::add(std::string name, ColumnData data, std::string unit, std::string description) {
  if (name.empty()) core::fail(core::ErrorCode::kInvalidArgument, "column name is empty");
  // FITS column names compare case-insensitively, so "X" and "x" would collide there.
  for (const auto& c : columns_)
    if (iequal(c.name, name))
      core::fail(core::ErrorCode::kInvalidArgument, "duplicate column '" + name + "'");
  Column col{std::move(name), std::move(unit), std::move(description), std::move(data)};
  if (!columns_.empty() && col.size() != num_rows())
    core::fail(core::ErrorCode::kInvalidArgument, "column '" + col.name + "' has " + std::to_string(col.size()) +
                                                      " rows, the table has " + std::to_string(num_rows()));
  columns_.push_back(std::move(col));
  return columns_.back();
}

std::size_t Table::num_rows() const { return columns_.empty() ? 0 : columns_.front().size(); }

const Column* Table::find(std::string_view name) const {
  for (const auto& c : columns_)
    if (c.name == name) return &c;
  for (const auto& c : columns_)
    if (iequal(c.name, name)) return &c;
  return nullptr;
}

const Column& Table::at(std::string_view name) const {
  const Column* c = find(name);
  if (!c) core::fail(core::ErrorCode::kInvalidArgument, "no column '" + std::string(name) + "'");
  return *c;
}

std::vector<double> Table::as_double(std::string_view name) const {
  return std::visit(
      [](const auto& v) {
        std::vector<double> out(v.size());
        for (std::size_t i = 0; i < v.size(); ++i) out[i] = static_cast<double>(v[i]);
        return out;
      },
      at(name).data);
}

namespace detail {

void validate_for_writing(const Table& table, const std::string& path) {
  if (table.columns().empty()) core::fail(core::ErrorCode::kInvalidArgument, path + ": table has no columns");
  const std::size_t rows = table.num_rows();
  auto printable = [](const std::string& s) {
    return std::all_of(s.begin(), s.end(), [](char c) { return c >= 32 && c <= 126; });
  };
  for (const auto& c : table.columns()) {
    const bool ok_name = !c.name.empty() && c.name.size() <= 68 &&
                         (std::isalpha(static_cast<unsigned char>(c.name[0])) || c.name[0] == '_') &&
                         std::all_of(c.name.begin(), c.name.end(), [](char ch) {
                           return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_';
                         });
    if (!ok_name)
      core::fail(core::ErrorCode::kInvalidArgument,
                 path + ": column name '" + c.name + "' must be letters, digits and '_' (at most 68)");
    if (c.size() != rows)  // columns() is mutable, so re-check what add() checked
      core::fail(core::ErrorCode::kInvalidArgument, path + ": column '" + c.name + "' has " +
                                                        std::to_string(c.size()) + " rows, the table has " +
                                                        std::to_string(rows));
    for (const auto& other : table.columns())
      if (&other != &c && iequal(other.name, c.name))
        core::fail(core::ErrorCode::kInvalidArgument, path + ": duplicate column '" + c.name + "'");
    if (!printable(c.unit) || !printable(c.description))
      core::fail(core::ErrorCode::kInvalidArgument,
                 path + ": unit or description of column '" + c.name + "' has non-ASCII characters");
  }
}

}  // namespace detail
}  // namespace anacal::io
