#pragma once
// An order-independent sum: each term is rounded once to a multiple of 2^-64 and accumulated in a
// 128-bit integer, so (a + b) + c == a + (b + c) bit for bit. Profile sums of catalogue halves,
// 90° pairs or many realisations therefore merge (and jackknife-subtract) exactly. Terms must
// satisfy |x| < 2^62; the quantum (5.4e-20) is far below double rounding of any lensing sum.
#include <cstdint>
#include <string>
#include <string_view>

namespace anacal::analysis {

class ExactSum {
 public:
  ExactSum() = default;
  // kInvalidArgument for a non-finite term or |x| >= 2^62 (the message says which).
  void add(double x);
  ExactSum& operator+=(const ExactSum& o) {
    v_ += o.v_;
    return *this;
  }
  ExactSum& operator-=(const ExactSum& o) {
    v_ -= o.v_;
    return *this;
  }
  friend ExactSum operator+(ExactSum a, const ExactSum& b) { return a += b; }
  friend ExactSum operator-(ExactSum a, const ExactSum& b) { return a -= b; }
  friend bool operator==(const ExactSum& a, const ExactSum& b) { return a.v_ == b.v_; }
  double value() const;  // the sum rounded to double
  // The exact state as 32 hex digits (two's complement), for files that merge exactly; from_hex
  // throws kInvalidArgument for anything else.
  std::string to_hex() const;
  static ExactSum from_hex(std::string_view text);

 private:
  __extension__ typedef __int128 Fixed;
  Fixed v_ = 0;
};

}  // namespace anacal::analysis
