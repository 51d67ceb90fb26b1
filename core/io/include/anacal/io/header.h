#pragma once
// FITS header keywords as an ordered list of cards, independent of CFITSIO.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <variant>
#include <vector>

namespace anacal::io {

using HeaderValue = std::variant<bool, std::int64_t, double, std::string>;

struct HeaderCard {
  std::string key;  // upper case; keys longer than 8 characters are written as HIERARCH
  HeaderValue value;
  std::string comment;
};

class Header {
 public:
  // Replaces an existing card with the same key (keys compare case-insensitively).
  void set(std::string_view key, HeaderValue value, std::string_view comment = {});
  void set(std::string_view key, const char* value, std::string_view comment = {}) {
    set(key, HeaderValue(std::string(value)), comment);
  }
  // Arithmetic values keep their kind: bool -> logical, integers -> int64, floating -> double
  // (without this, overload resolution would turn a double into an int).
  template <typename T>
    requires std::is_arithmetic_v<T>
  void set(std::string_view key, T value, std::string_view comment = {}) {
    if constexpr (std::is_same_v<T, bool>) {
      set(key, HeaderValue(value), comment);
    } else if constexpr (std::is_integral_v<T>) {
      set(key, HeaderValue(static_cast<std::int64_t>(value)), comment);
    } else {
      set(key, HeaderValue(static_cast<double>(value)), comment);
    }
  }
  void add_history(std::string_view text) { history_.emplace_back(text); }
  void add_comment(std::string_view text) { comments_.emplace_back(text); }

  const HeaderCard* find(std::string_view key) const;
  bool contains(std::string_view key) const { return find(key) != nullptr; }
  // Typed getters: std::nullopt when absent; integers convert to double; a value of another type
  // throws core::Error(kInvalidArgument) naming the key.
  std::optional<double> get_double(std::string_view key) const;
  std::optional<std::int64_t> get_int(std::string_view key) const;
  std::optional<std::string> get_string(std::string_view key) const;
  std::optional<bool> get_bool(std::string_view key) const;

  const std::vector<HeaderCard>& cards() const { return cards_; }
  const std::vector<std::string>& history() const { return history_; }
  const std::vector<std::string>& comments() const { return comments_; }

 private:
  std::vector<HeaderCard> cards_;
  std::vector<std::string> history_;
  std::vector<std::string> comments_;
};

// Provenance and convention cards every FITS file the project writes carries: ORIGIN, ANACALV,
// GITSHA, DATE, PIXCONV, XAXIS = 'column', YAXIS = 'row', SHEARCON (core/version.h).
void add_standard_cards(Header& header);

}  // namespace anacal::io
