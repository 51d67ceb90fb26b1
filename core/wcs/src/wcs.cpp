#include "anacal/wcs/wcs.h"

#include <wcslib/wcs.h>
#include <wcslib/wcserr.h>
#include <wcslib/wcsfix.h>
#include <wcslib/wcsmath.h>
#include <wcslib/wcshdr.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <numbers>
#include <regex>

#include "anacal/core/error.h"

namespace anacal::wcs {
namespace {

using core::ErrorCode;

// FITS pixel coordinates are 1-based with pixel centres on integers; ours are 0-based. The one place
// the two meet.
constexpr double kFitsOrigin = 1.0;

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kArcsecPerRad = 180.0 / std::numbers::pi * 3600.0;

void enable_wcslib_messages() {
  static std::once_flag once;
  std::call_once(once, [] { wcserr_enable(1); });
}

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

// Keys of the primary (unlettered) WCS and of SIP / TPV, kept in catalogue headers.
bool is_wcs_key(const std::string& key) {
  static const std::regex kPattern(
      "(CTYPE|CUNIT|CRVAL|CRPIX|CDELT|CROTA|CNAME|CRDER|CSYER)[0-9]+|(CD|PC|PV|PS)[0-9]+_[0-9]+|"
      "(A|B|AP|BP)_[0-9]+_[0-9]+|(A|B|AP|BP)_ORDER|(A|B)_DMAX|"
      "LONPOLE|LATPOLE|RADESYS|RADECSYS|EQUINOX|EPOCH|WCSAXES|WCSNAME|MJD-OBS|DATE-OBS|MJDREF|MJD-REF");
  return std::regex_match(key, kPattern);
}

bool is_core_wcs_key(const std::string& key) {
  static const std::regex kPattern("(CTYPE|CRVAL|CRPIX|CDELT|CROTA)[0-9]+|(CD|PC)[0-9]+_[0-9]+");
  return std::regex_match(key, kPattern);
}

std::string format_card(const io::HeaderCard& card) {
  if (card.key.size() > 8) return {};
  char buf[96];
  if (const auto* b = std::get_if<bool>(&card.value)) {
    std::snprintf(buf, sizeof buf, "%-8s= %20s", card.key.c_str(), *b ? "T" : "F");
  } else if (const auto* i = std::get_if<std::int64_t>(&card.value)) {
    std::snprintf(buf, sizeof buf, "%-8s= %20lld", card.key.c_str(), static_cast<long long>(*i));
  } else if (const auto* d = std::get_if<double>(&card.value)) {
    if (!std::isfinite(*d)) return {};
    char num[40];
    std::snprintf(num, sizeof num, "%.17G", *d);
    std::string v(num);
    if (v.find_first_of(".E") == std::string::npos) v += ".0";  // a real, not an integer
    std::snprintf(buf, sizeof buf, "%-8s= %20s", card.key.c_str(), v.c_str());
  } else {
    std::string quoted = "'";
    for (char c : std::get<std::string>(card.value)) {
      quoted += c;
      if (c == '\'') quoted += '\'';
    }
    while (quoted.size() < 9) quoted += ' ';
    quoted += '\'';
    if (10 + quoted.size() > 80) return {};
    std::snprintf(buf, sizeof buf, "%-8s= %s", card.key.c_str(), quoted.c_str());
  }
  std::string out(buf);
  if (out.size() > 80) return {};
  out.resize(80, ' ');
  return out;
}

std::string wcslib_message(const wcsprm* w, int status) {
  if (w && w->err && w->err->msg[0]) return w->err->msg;
  if (status > 0 && status < 14) return wcs_errmsg[status];
  return "wcslib status " + std::to_string(status);
}

struct WcsprmDeleter {
  void operator()(wcsprm* w) const {
    wcsfree(w);
    delete w;
  }
};

}  // namespace

struct Wcs::Impl {
  std::unique_ptr<wcsprm, WcsprmDeleter> prm;
  std::string what;
  mutable std::mutex lock;  // wcsp2s/wcss2p use the struct's scratch memory
};

Wcs::Wcs(std::unique_ptr<Impl> impl, io::Header cards) : impl_(std::move(impl)), cards_(std::move(cards)) {}
Wcs::Wcs(Wcs&&) noexcept = default;
Wcs& Wcs::operator=(Wcs&&) noexcept = default;
Wcs::~Wcs() = default;

std::string header_text(const io::Header& header) {
  std::string text;
  for (const io::HeaderCard& card : header.cards()) text += format_card(card);
  std::string end = "END";
  end.resize(80, ' ');
  return text + end;
}

bool Wcs::has_wcs_cards(const io::Header& header) {
  return std::any_of(header.cards().begin(), header.cards().end(),
                     [](const io::HeaderCard& c) { return is_core_wcs_key(upper(c.key)); });
}

std::optional<Wcs> Wcs::from_header(const io::Header& header, const std::string& what) {
  for (const io::HeaderCard& c : header.cards()) {
    const std::string k = upper(c.key);
    // Paper IV's record-valued distortions repeat their key (DP1 = 'NAXES: 2', DP1 = ...), which a
    // Header (one card per key) cannot hold: refuse rather than evaluate a truncated distortion.
    if (k.rfind("CPDIS", 0) == 0 || k.rfind("CQDIS", 0) == 0)
      core::fail(ErrorCode::kInvalidArgument,
                 what + ": the WCS uses a Paper IV record-valued distortion (" + k +
                     "), which is not supported (SIP and TPV are)");
  }
  std::optional<Wcs> w = from_header_text(header_text(header), what);
  if (w) {
    io::Header cards;
    for (const io::HeaderCard& c : header.cards())
      if (is_wcs_key(upper(c.key))) cards.set(c.key, c.value, c.comment);
    w->cards_ = std::move(cards);
  }
  return w;
}

std::optional<Wcs> Wcs::from_header_text(const std::string& text, const std::string& what) {
  enable_wcslib_messages();
  std::string buffer = text;
  const int nkeyrec = static_cast<int>(buffer.size() / 80);
  int nreject = 0, nwcs = 0;
  wcsprm* all = nullptr;
  const int status = wcspih(buffer.data(), nkeyrec, WCSHDR_all, 0, &nreject, &nwcs, &all);
  if (status != 0)
    core::fail(ErrorCode::kInvalidArgument, what + ": wcslib cannot parse the header's WCS: " + wcslib_message(nullptr, status));
  struct Release {
    int* n;
    wcsprm** w;
    ~Release() { wcsvfree(n, w); }
  } release{&nwcs, &all};
  const wcsprm* primary = nullptr;
  for (int i = 0; i < nwcs; ++i)
    if (all[i].alt[0] == ' ' || all[i].alt[0] == '\0') primary = &all[i];
  if (primary == nullptr || primary->naxis < 2) return std::nullopt;

  auto impl = std::make_unique<Impl>();
  impl->what = what;
  impl->prm.reset(new wcsprm{});
  impl->prm->flag = -1;
  // The image is 2-D: keep its first two pixel axes (a degenerate third axis is common).
  int nsub = 2;
  int axes[2] = {1, 2};
  if (const int st = wcssub(1, primary, &nsub, axes, impl->prm.get()); st != 0)
    core::fail(ErrorCode::kInvalidArgument, what + ": wcslib cannot use the header's WCS: " + wcslib_message(impl->prm.get(), st));
  wcsprm* w = impl->prm.get();
  // Translate non-standard usage (units such as 'DEG', the NCP projection). Not cdfix: it turns a
  // zero row of the CD matrix into 1 deg/pixel instead of refusing a singular matrix.
  unitfix(1, w);
  celfix(w);
  if (const int st = wcsset(w); st != 0)
    core::fail(ErrorCode::kInvalidArgument, what + ": wcslib rejects the header's WCS: " + wcslib_message(w, st));
  if (w->lng < 0 || w->lat < 0) return std::nullopt;  // linear or spectral axes only
  return Wcs(std::move(impl), io::Header{});
}

SkyPosition Wcs::pixel_to_sky(PixelPosition p) const {
  const PixelPosition one[1] = {p};
  return pixel_to_sky(std::span<const PixelPosition>(one))[0];
}

std::vector<SkyPosition> Wcs::pixel_to_sky(std::span<const PixelPosition> pixels) const {
  std::vector<SkyPosition> sky = pixel_to_sky_or_nan(pixels);
  for (std::size_t k = 0; k < sky.size(); ++k)
    if (!std::isfinite(sky[k].ra) || !std::isfinite(sky[k].dec))
      core::fail(ErrorCode::kInvalidArgument, impl_->what + ": the WCS cannot convert pixel (" + std::to_string(pixels[k].x) +
                                                  ", " + std::to_string(pixels[k].y) + ") to the sky (outside the projection)");
  return sky;
}

std::vector<SkyPosition> Wcs::pixel_to_sky_or_nan(std::span<const PixelPosition> pixels) const {
  const std::size_t n = pixels.size();
  std::vector<SkyPosition> out(n);
  if (n == 0) return out;
  std::vector<double> pix(2 * n), img(2 * n), world(2 * n), phi(n), theta(n);
  std::vector<int> stat(n);
  for (std::size_t k = 0; k < n; ++k) {
    pix[2 * k] = pixels[k].x + kFitsOrigin;
    pix[2 * k + 1] = pixels[k].y + kFitsOrigin;
  }
  int status = 0;
  {
    std::lock_guard<std::mutex> guard(impl_->lock);
    status = wcsp2s(impl_->prm.get(), static_cast<int>(n), 2, pix.data(), img.data(), phi.data(), theta.data(),
                    world.data(), stat.data());
  }
  if (status != 0 && status != WCSERR_BAD_PIX)
    core::fail(ErrorCode::kInvalidArgument, impl_->what + ": wcslib cannot convert pixels to the sky: " +
                                                wcslib_message(impl_->prm.get(), status));
  const int lng = impl_->prm->lng, lat = impl_->prm->lat;
  for (std::size_t k = 0; k < n; ++k) {
    if (stat[k] != 0) {
      out[k] = {std::nan(""), std::nan("")};
      continue;
    }
    double ra = std::fmod(world[2 * k + lng], 360.0);
    if (ra < 0) ra += 360.0;
    out[k] = {ra, world[2 * k + lat]};
  }
  return out;
}

PixelPosition Wcs::sky_to_pixel(SkyPosition s) const {
  double world[2], img[2], pix[2], phi = 0, theta = 0;
  int stat = 0;
  world[impl_->prm->lng] = s.ra;
  world[impl_->prm->lat] = s.dec;
  int status = 0;
  {
    std::lock_guard<std::mutex> guard(impl_->lock);
    status = wcss2p(impl_->prm.get(), 1, 2, world, &phi, &theta, img, pix, &stat);
  }
  if (status != 0 || !std::isfinite(pix[0]) || !std::isfinite(pix[1]))
    core::fail(ErrorCode::kInvalidArgument, impl_->what + ": the WCS cannot convert (RA, Dec) = (" + std::to_string(s.ra) +
                                                ", " + std::to_string(s.dec) + ") deg to a pixel: " +
                                                wcslib_message(impl_->prm.get(), status));
  return {pix[0] - kFitsOrigin, pix[1] - kFitsOrigin};
}

LocalFrame Wcs::local_frame(PixelPosition p) const {
  // Central differences of the gnomonic (tangent-plane) coordinates about the pixel's own sky
  // position: exact to O(h^2) in the WCS's third derivatives, free of the RA wrap and cos(Dec). The
  // step is 8 pixels: the sky positions carry ~1e-10 arcsec of rounding (RA ~ 100 deg in double),
  // a relative 6e-11 of the difference at 0.2"/pixel, while the projections and distortions curve
  // on scales of thousands of pixels (the O(h^2) term stays below 1e-8).
  constexpr double h = 8.0;
  const PixelPosition pts[5] = {p, {p.x + h, p.y}, {p.x - h, p.y}, {p.x, p.y + h}, {p.x, p.y - h}};
  const std::vector<SkyPosition> s = pixel_to_sky(std::span<const PixelPosition>(pts));
  const double a0 = s[0].ra * kDeg, d0 = s[0].dec * kDeg;
  auto tangent = [&](const SkyPosition& q, double& xi, double& eta) {
    const double a = q.ra * kDeg, d = q.dec * kDeg;
    const double cosc = std::sin(d0) * std::sin(d) + std::cos(d0) * std::cos(d) * std::cos(a - a0);
    xi = std::cos(d) * std::sin(a - a0) / cosc * kArcsecPerRad;
    eta = (std::cos(d0) * std::sin(d) - std::sin(d0) * std::cos(d) * std::cos(a - a0)) / cosc * kArcsecPerRad;
  };
  double xi[5], eta[5];
  for (int k = 1; k < 5; ++k) tangent(s[k], xi[k], eta[k]);
  LocalFrame f;
  f.jacobian = {(xi[1] - xi[2]) / (2 * h), (xi[3] - xi[4]) / (2 * h), (eta[1] - eta[2]) / (2 * h),
                (eta[3] - eta[4]) / (2 * h)};
  const auto [a, b, c, d] = f.jacobian;
  const double det = a * d - b * c;
  if (!(std::fabs(det) > 0) || !std::isfinite(det))
    core::fail(ErrorCode::kInvalidArgument, impl_->what + ": the WCS is degenerate at pixel (" + std::to_string(p.x) +
                                                ", " + std::to_string(p.y) + ") (zero Jacobian determinant)");
  f.pixel_scale = std::sqrt(std::fabs(det));
  f.position_angle = std::atan2(b, d) / kDeg;
  f.parity = det < 0 ? +1 : -1;
  const double q = a * a + b * b + c * c + d * d;
  const double root = std::sqrt(std::max(0.0, q * q - 4 * det * det));
  const double smax = std::sqrt(0.5 * (q + root)), smin = std::sqrt(std::max(0.0, 0.5 * (q - root)));
  f.anisotropy = smax / smin - 1.0;
  return f;
}

std::string Wcs::ctype_longitude() const { return impl_->prm->ctype[impl_->prm->lng]; }
std::string Wcs::ctype_latitude() const { return impl_->prm->ctype[impl_->prm->lat]; }
std::string Wcs::radesys() const { return impl_->prm->radesys; }
double Wcs::equinox() const {
  const double e = impl_->prm->equinox;
  return undefined(e) ? std::nan("") : e;
}
bool Wcs::equatorial() const {
  return ctype_longitude().rfind("RA", 0) == 0 && ctype_latitude().rfind("DEC", 0) == 0;
}
bool Wcs::has_distortion() const { return impl_->prm->lin.dispre != nullptr || impl_->prm->lin.disseq != nullptr; }

ShearRotation shear_rotation(const LocalFrame& frame) {
  const auto [a, b, c, d] = frame.jacobian;
  ShearRotation r;
  // J = s R(phi) (proper) or s R(phi) diag(1, -1) (mirrored): a direction at angle beta in the pixel
  // frame lies at phi + beta (or phi - beta) in (east, north), so e -> e^{2 i phi} e (or conj(e)).
  r.mirror = frame.parity > 0;
  const double phi = r.mirror ? std::atan2(c + b, a - d) : std::atan2(c - b, a + d);
  r.cos2phi = std::cos(2 * phi);
  r.sin2phi = std::sin(2 * phi);
  return r;
}

void ShearRotation::apply(double& a1, double& a2) const {
  const double b2 = mirror ? -a2 : a2;
  const double n1 = cos2phi * a1 - sin2phi * b2;
  const double n2 = sin2phi * a1 + cos2phi * b2;
  a1 = n1;
  a2 = n2;
}

void ShearRotation::apply_diagonal(double& r11, double& r22) const {
  const double c2 = cos2phi * cos2phi, s2 = sin2phi * sin2phi;
  const double n11 = c2 * r11 + s2 * r22, n22 = s2 * r11 + c2 * r22;
  r11 = n11;
  r22 = n22;
}

SkyPosition parse_radec(const std::string& text, const std::string& option) {
  const auto comma = text.find(',');
  auto number = [&](const std::string& part, const char* name) {
    std::size_t used = 0;
    double v = std::nan("");
    try {
      v = std::stod(part, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    while (used < part.size() && std::isspace(static_cast<unsigned char>(part[used]))) ++used;
    if (used == 0 || used != part.size() || !std::isfinite(v))
      core::fail(ErrorCode::kInvalidArgument, option + " '" + text + "': " + name + " is not a number (give RA,DEC in degrees)");
    return v;
  };
  if (comma == std::string::npos || text.find(',', comma + 1) != std::string::npos)
    core::fail(ErrorCode::kInvalidArgument, option + " '" + text + "': expected RA,DEC in degrees");
  const SkyPosition s{number(text.substr(0, comma), "RA"), number(text.substr(comma + 1), "Dec")};
  if (s.ra < 0 || s.ra >= 360)
    core::fail(ErrorCode::kInvalidArgument, option + " '" + text + "': RA must be in [0, 360) degrees");
  if (std::fabs(s.dec) > 90)
    core::fail(ErrorCode::kInvalidArgument, option + " '" + text + "': Dec must be in [-90, 90] degrees");
  return s;
}

double angular_distance_deg(SkyPosition p, SkyPosition q) {
  const double d1 = p.dec * kDeg, d2 = q.dec * kDeg, da = (q.ra - p.ra) * kDeg;
  const double s = std::sin(0.5 * (d2 - d1)), t = std::sin(0.5 * da);
  const double h = s * s + std::cos(d1) * std::cos(d2) * t * t;
  return 2.0 * std::asin(std::min(1.0, std::sqrt(h))) / kDeg;
}

}  // namespace anacal::wcs
