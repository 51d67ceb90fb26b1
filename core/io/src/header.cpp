#include "anacal/io/header.h"

#include <algorithm>
#include <cctype>
#include <ctime>

#include "anacal/core/error.h"
#include "anacal/core/version.h"

namespace anacal::io {
namespace {

std::string normalise_key(std::string_view key) {
  std::string out;
  const auto first = key.find_first_not_of(' ');
  const auto last = key.find_last_not_of(' ');
  if (first != std::string_view::npos) key = key.substr(first, last - first + 1);
  else key = {};
  out.reserve(key.size());
  for (char c : key) out.push_back(static_cast<char>(std::toupper(static_cast<unsigned char>(c))));
  return out;
}

const char* type_name(const HeaderValue& v) {
  switch (v.index()) {
    case 0: return "bool";
    case 1: return "integer";
    case 2: return "float";
    default: return "string";
  }
}

[[noreturn]] void wrong_type(std::string_view key, const HeaderValue& v, const char* wanted) {
  core::fail(core::ErrorCode::kInvalidArgument, "header keyword " + std::string(key) + " is a " +
                                                    type_name(v) + ", expected a " + wanted);
}

std::string utc_now_iso() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return buf;
}

}  // namespace

void Header::set(std::string_view key, HeaderValue value, std::string_view comment) {
  std::string k = normalise_key(key);
  if (k.empty()) core::fail(core::ErrorCode::kInvalidArgument, "empty header keyword");
  if (k == "HISTORY" || k == "COMMENT")
    core::fail(core::ErrorCode::kInvalidArgument,
               "header keyword " + k + " is commentary; use add_history/add_comment");
  for (auto& card : cards_) {
    if (card.key == k) {
      card.value = std::move(value);
      card.comment = std::string(comment);
      return;
    }
  }
  cards_.push_back(HeaderCard{std::move(k), std::move(value), std::string(comment)});
}

const HeaderCard* Header::find(std::string_view key) const {
  const std::string k = normalise_key(key);
  for (const auto& card : cards_)
    if (card.key == k) return &card;
  return nullptr;
}

std::optional<double> Header::get_double(std::string_view key) const {
  const HeaderCard* c = find(key);
  if (!c) return std::nullopt;
  if (const auto* d = std::get_if<double>(&c->value)) return *d;
  if (const auto* i = std::get_if<std::int64_t>(&c->value)) return static_cast<double>(*i);
  wrong_type(c->key, c->value, "number");
}

std::optional<std::int64_t> Header::get_int(std::string_view key) const {
  const HeaderCard* c = find(key);
  if (!c) return std::nullopt;
  if (const auto* i = std::get_if<std::int64_t>(&c->value)) return *i;
  wrong_type(c->key, c->value, "integer");
}

std::optional<std::string> Header::get_string(std::string_view key) const {
  const HeaderCard* c = find(key);
  if (!c) return std::nullopt;
  if (const auto* s = std::get_if<std::string>(&c->value)) return *s;
  wrong_type(c->key, c->value, "string");
}

std::optional<bool> Header::get_bool(std::string_view key) const {
  const HeaderCard* c = find(key);
  if (!c) return std::nullopt;
  if (const auto* b = std::get_if<bool>(&c->value)) return *b;
  wrong_type(c->key, c->value, "bool");
}

void add_standard_cards(Header& header) {
  header.set("ORIGIN", "anacald", "software that wrote this file");
  header.set("ANACALV", core::product_version(), "anacald version");
  header.set("GITSHA", core::git_revision(), "anacald git revision");
  header.set("DATE", utc_now_iso(), "UTC date this file was written");
  header.set("PIXCONV", core::kPixelConvention, "pixel coordinate convention");
  header.set("XAXIS", "column", "x is the column index (NAXIS1)");
  header.set("YAXIS", "row", "y is the row index (NAXIS2)");
  header.set("SHEARCON", core::kShearConvention, "shear sign convention");
}

}  // namespace anacal::io
