#include "anacal/mask/mask.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>

#include "anacal/core/error.h"
#include "anacal/core/number_text.h"

namespace anacal::mask {
namespace {

[[noreturn]] void invalid(const std::string& message) { core::fail(core::ErrorCode::kInvalidArgument, message); }

std::string size_text(std::int64_t nx, std::int64_t ny) { return std::to_string(nx) + "x" + std::to_string(ny); }

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return {};
  return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

// The MP_<NAME> cards of a mask plane's header: plane name -> bit number.
std::vector<std::pair<std::string, std::int64_t>> mask_planes(const io::Header& header) {
  std::vector<std::pair<std::string, std::int64_t>> planes;
  for (const io::HeaderCard& card : header.cards()) {
    const std::string key = upper(card.key);
    if (key.size() <= 3 || key.compare(0, 3, "MP_") != 0) continue;
    if (const auto bit = header.get_int(card.key)) planes.emplace_back(key.substr(3), *bit);
  }
  return planes;
}

std::string plane_list(const std::vector<std::pair<std::string, std::int64_t>>& planes) {
  if (planes.empty()) return "the header defines no planes (no MP_* cards)";
  std::string s = "the header defines";
  for (const auto& [name, bit] : planes) s += " " + name + "=" + std::to_string(bit);
  return s;
}

std::uint64_t bit_of(std::int64_t bit, const std::string& name) {
  if (bit < 0 || bit > 63) invalid("mask bits: plane " + name + " has bit number " + std::to_string(bit) + ", not in [0, 63]");
  return std::uint64_t{1} << bit;
}

}  // namespace

std::vector<StarDisc> add_star_discs(MaskImage& mask, const std::vector<BrightStar>& stars, std::uint8_t bit) {
  std::vector<StarDisc> discs;
  // Beyond this a centre or radius cannot be an int in AnaCal either; such a star is skipped.
  constexpr double kLimit = 1e9;
  for (const BrightStar& s : stars) {
    if (!std::isfinite(s.r) || s.r < 0 || !std::isfinite(s.x) || !std::isfinite(s.y)) continue;
    if (std::fabs(s.x) > kLimit || std::fabs(s.y) > kLimit || s.r > kLimit) continue;
    StarDisc d;
    d.xc = static_cast<std::int64_t>(static_cast<int>(s.x + 0.5));  // truncation toward zero, as AnaCal
    d.yc = static_cast<std::int64_t>(static_cast<int>(s.y + 0.5));
    d.radius = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::round(s.r)));
    discs.push_back(d);
    const std::int64_t r = d.radius, r2 = r * r;
    const std::int64_t y0 = std::max<std::int64_t>(0, d.yc - r + 1), y1 = std::min(mask.ny() - 1, d.yc + r - 1);
    const std::int64_t x0 = std::max<std::int64_t>(0, d.xc - r + 1), x1 = std::min(mask.nx() - 1, d.xc + r - 1);
    for (std::int64_t j = y0; j <= y1; ++j) {
      std::uint8_t* row = mask.data() + j * mask.nx();
      const std::int64_t dy2 = (j - d.yc) * (j - d.yc);
      for (std::int64_t i = x0; i <= x1; ++i)
        if ((i - d.xc) * (i - d.xc) + dy2 < r2) row[i] |= bit;
    }
  }
  return discs;
}

MaskBits parse_mask_bits(const std::string& text, const io::Header& mask_header) {
  const std::string t = trim(text);
  if (t.empty()) return std::nullopt;
  if (std::isdigit(static_cast<unsigned char>(t[0]))) {
    const bool hex = t.size() > 2 && t[0] == '0' && (t[1] == 'x' || t[1] == 'X');
    const std::string digits = hex ? t.substr(2) : t;
    std::uint64_t value = 0;
    for (char c : digits) {
      const int d = std::isdigit(static_cast<unsigned char>(c)) ? c - '0'
                    : hex && std::isxdigit(static_cast<unsigned char>(c))
                        ? std::tolower(static_cast<unsigned char>(c)) - 'a' + 10
                        : -1;
      const std::uint64_t base = hex ? 16 : 10;
      if (d < 0) invalid("--mask-bits '" + text + "': not a number (decimal, 0x hex) or a list of mask-plane names");
      if (value > (std::numeric_limits<std::uint64_t>::max() - static_cast<std::uint64_t>(d)) / base)
        invalid("--mask-bits '" + text + "': more than 64 bits");
      value = value * base + static_cast<std::uint64_t>(d);
    }
    if (digits.empty() || value == 0) invalid("--mask-bits '" + text + "': must select at least one bit (> 0)");
    return value;
  }
  const auto planes = mask_planes(mask_header);
  std::uint64_t bits = 0;
  std::size_t start = 0;
  while (start <= t.size()) {
    const std::size_t comma = std::min(t.find(',', start), t.size());
    const std::string name = upper(trim(t.substr(start, comma - start)));
    start = comma + 1;
    if (name.empty()) invalid("--mask-bits '" + text + "': an empty plane name");
    const auto it = std::find_if(planes.begin(), planes.end(), [&](const auto& p) { return p.first == name; });
    if (it == planes.end())
      invalid("--mask-bits: no mask plane " + name + " (no MP_" + name + " card in the mask header; " + plane_list(planes) + ")");
    bits |= bit_of(it->second, name);
  }
  return bits;
}

MaskBits lsst_mask_bits(const io::Header& mask_header) {
  const auto planes = mask_planes(mask_header);
  if (planes.empty()) return (1u << 0) | (1u << 1) | (1u << 2) | (1u << 3) | (1u << 4) | (1u << 7) | (1u << 8);
  std::uint64_t bits = 0;
  for (const char* name : {"BAD", "SAT", "INTRP", "CR", "EDGE", "SUSPECT", "NO_DATA", "BRIGHT_OBJECT", "STREAK", "UNMASKEDNAN"}) {
    const auto it = std::find_if(planes.begin(), planes.end(), [&](const auto& p) { return p.first == name; });
    if (it != planes.end()) bits |= bit_of(it->second, name);
  }
  if (bits == 0) invalid("mask planes (lsst preset): the header's MP_* cards name none of BAD, SAT, INTRP, CR, EDGE, SUSPECT, NO_DATA (" + plane_list(planes) + "); give --mask-bits");
  return bits;
}

std::string describe(const MaskBits& bits) {
  if (!bits) return "nonzero";
  static const char* digits = "0123456789abcdef";
  std::string hex;
  for (std::uint64_t v = *bits; v; v >>= 4) hex.insert(hex.begin(), digits[v & 15]);
  return "0x" + hex;
}

std::int64_t add_pixel_mask(MaskImage& mask, const core::ImageD& plane, const MaskBits& bits, const std::string& name) {
  if (plane.nx() != mask.nx() || plane.ny() != mask.ny())
    invalid(name + ": the mask is " + size_text(plane.nx(), plane.ny()) + " but the image is " + size_text(mask.nx(), mask.ny()));
  std::int64_t masked = 0, nonfinite = 0, fractional = 0;
  const double* v = plane.data();
  std::uint8_t* m = mask.data();
  for (std::size_t k = 0; k < plane.size(); ++k) {
    const double value = v[k];
    bool hit;
    if (!std::isfinite(value)) {
      ++nonfinite;
      continue;
    }
    if (!bits) {
      hit = value != 0;
    } else {
      if (value != std::trunc(value) || std::fabs(value) > 9.2e18) {
        ++fractional;
        continue;
      }
      hit = (static_cast<std::uint64_t>(static_cast<std::int64_t>(value)) & *bits) != 0;
    }
    if (hit) {
      m[k] |= kPixelMask;
      ++masked;
    }
  }
  if (nonfinite > 0) invalid(name + ": the mask has " + std::to_string(nonfinite) + " non-finite values");
  if (fractional > 0)
    invalid(name + ": " + std::to_string(fractional) + " mask values are not integers, so mask bits " + describe(bits) +
            " cannot select them (drop --mask-bits to mask every nonzero value)");
  return masked;
}

std::int64_t mask_nonfinite(MaskImage& mask, core::ImageD& image) {
  if (image.nx() != mask.nx() || image.ny() != mask.ny()) invalid("mask_nonfinite: image and mask shapes differ");
  std::int64_t n = 0;
  double* v = image.data();
  std::uint8_t* m = mask.data();
  for (std::size_t k = 0; k < image.size(); ++k) {
    if (std::isfinite(v[k])) continue;
    v[k] = 0;
    m[k] |= kNonFinite;
    ++n;
  }
  return n;
}

void zero_masked(core::ImageD& image, const MaskImage& mask) {
  if (image.nx() != mask.nx() || image.ny() != mask.ny())
    invalid("cannot apply a " + size_text(mask.nx(), mask.ny()) + " mask to a " + size_text(image.nx(), image.ny()) + " image");
  double* v = image.data();
  const std::uint8_t* m = mask.data();
  for (std::size_t k = 0; k < image.size(); ++k)
    if (m[k]) v[k] = 0.0;
}

MaskCounts count(const MaskImage& mask) {
  MaskCounts c;
  c.pixels = static_cast<std::int64_t>(mask.size());
  for (const std::uint8_t m : mask.values()) {
    c.masked += m != 0;
    c.pixel_mask += (m & kPixelMask) != 0;
    c.star_disc += (m & kStarDisc) != 0;
    c.non_finite += (m & kNonFinite) != 0;
  }
  return c;
}

GaussianAperture::GaussianAperture(double sigma_pixels) : sigma_(sigma_pixels) {
  if (!(sigma_pixels > 0) || !std::isfinite(sigma_pixels) || sigma_pixels > 1e4)
    invalid("mask aperture: sigma must be finite and in (0, 1e4] pixels, got " + core::format_significant(sigma_pixels, 10));
  half_ = static_cast<int>(std::ceil(3 * sigma_pixels));
  const int side = 2 * half_ + 1;
  weights_.resize(static_cast<std::size_t>(side) * side);
  for (int dy = -half_; dy <= half_; ++dy)
    for (int dx = -half_; dx <= half_; ++dx) {
      const double w = std::exp(-(dx * dx + dy * dy) / (2 * sigma_pixels * sigma_pixels));
      weights_[static_cast<std::size_t>((dy + half_) * side + dx + half_)] = w;
      total_ += w;
    }
}

double GaussianAperture::masked_fraction(const MaskImage& mask, double x, double y, std::uint8_t bits) const {
  if (!std::isfinite(x) || !std::isfinite(y)) return 1.0;
  const double xr = std::round(x), yr = std::round(y);
  if (std::fabs(xr) > 1e15 || std::fabs(yr) > 1e15) return 1.0;
  const auto xi = static_cast<std::int64_t>(xr), yi = static_cast<std::int64_t>(yr);
  const int side = 2 * half_ + 1;
  double masked = 0;
  for (int dy = -half_; dy <= half_; ++dy) {
    const std::int64_t j = yi + dy;
    const double* w = weights_.data() + static_cast<std::size_t>((dy + half_) * side + half_);
    for (int dx = -half_; dx <= half_; ++dx) {
      const std::int64_t i = xi + dx;
      const bool outside = j < 0 || j >= mask.ny() || i < 0 || i >= mask.nx();
      if (outside || (mask(j, i) & bits) != 0) masked += w[dx];
    }
  }
  return std::clamp(masked / total_, 0.0, 1.0);
}

}  // namespace anacal::mask
