#pragma once
// The celestial world coordinate system of a 2-D image, parsed and evaluated by wcslib (WCS papers
// I-IV: CD, PC + CDELT, CROTA2, every projection wcslib knows, SIP and the other distortions). Pixel
// coordinates here are the project's: 0-based, pixel centres on integers, x = column, y = row; the
// FITS 1-based convention is converted in one place (wcs.cpp, kFitsOrigin).
//
// Thread safety: wcslib's wcsprm keeps scratch memory for the transformations, so one Wcs is not
// safe for concurrent wcsp2s/wcss2p calls; every transformation takes the object's lock. Convert
// many positions with the batch calls (one lock, one wcslib call).
//
// Errors are core::Error(kInvalidArgument) naming `what` (the file) and wcslib's own message: a
// header whose WCS wcslib rejects, a position outside the projection's domain, a WCS that cannot
// be inverted.
#include <array>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "anacal/io/header.h"

namespace anacal::wcs {

struct PixelPosition {
  double x = 0, y = 0;  // 0-based, pixel centres on integers
};

struct SkyPosition {
  double ra = 0, dec = 0;  // degrees
};

// The WCS at one pixel, from the Jacobian of the sky offsets on the tangent plane at that pixel's
// sky position: xi towards east, eta towards north, both in arcsec.
struct LocalFrame {
  // d(xi, eta) / d(x, y) [arcsec / pixel]: {dxi/dx, dxi/dy, deta/dx, deta/dy}.
  std::array<double, 4> jacobian{};
  double pixel_scale = 0;  // sqrt|det J| [arcsec]
  // Position angle of the pixel +y axis, east of north, degrees in (-180, 180].
  double position_angle = 0;
  // +1 when det J < 0: the sky as seen on the sky (north up, east left; x to the west); -1 when
  // mirrored (east right of north).
  int parity = 0;
  // How far the pixel is from square: sigma_max / sigma_min - 1 of J's singular values.
  double anisotropy = 0;
};

// A spin-2 quantity (e1, e2) of the pixel frame expressed in the sky frame (docs/design/wcs.md §3):
// the frame whose first axis points east and second north, e1 > 0 elongated east-west, e2 > 0
// elongated north-east / south-west. For parity +1 images the pixel frame is mirrored with respect
// to (east, north), so e2 changes sign before the rotation.
struct ShearRotation {
  bool mirror = false;     // e2 -> -e2 first (parity +1)
  double cos2phi = 1, sin2phi = 0;
  // (a1, a2) in the pixel frame -> in the sky frame (ellipticities and d/dg vectors).
  void apply(double& a1, double& a2) const;
  // The diagonal of a response tensor d(e_i)/d(g_j) whose off-diagonal is not measured (taken as 0):
  // R'11 = c^2 R11 + s^2 R22, R'22 = s^2 R11 + c^2 R22 with c, s = cos 2 phi, sin 2 phi.
  void apply_diagonal(double& r11, double& r22) const;
};
ShearRotation shear_rotation(const LocalFrame& frame);

class Wcs {
 public:
  // The primary (unlettered) celestial WCS of a header; nullopt when the header has no celestial
  // axes (no CTYPE with a celestial type, e.g. only PIXSCALE, or a linear CD/CDELT without CTYPE).
  static std::optional<Wcs> from_header(const io::Header& header, const std::string& what);
  // The same from FITS header text (80-character cards, as fits_hdr2str gives).
  static std::optional<Wcs> from_header_text(const std::string& text, const std::string& what);
  // Whether a header carries any card of a primary WCS (CTYPEi, CRPIXi, CRVALi, CDi_j, PCi_j, CDELTi,
  // CROTAi): used to say "the header has WCS cards but no celestial axes".
  static bool has_wcs_cards(const io::Header& header);

  Wcs(Wcs&&) noexcept;
  Wcs& operator=(Wcs&&) noexcept;
  ~Wcs();

  SkyPosition pixel_to_sky(PixelPosition p) const;
  PixelPosition sky_to_pixel(SkyPosition s) const;
  std::vector<SkyPosition> pixel_to_sky(std::span<const PixelPosition> pixels) const;
  // Positions outside the projection's domain give NaN instead of an error.
  std::vector<SkyPosition> pixel_to_sky_or_nan(std::span<const PixelPosition> pixels) const;

  LocalFrame local_frame(PixelPosition p) const;

  // "RA---TAN-SIP", "DEC--TAN-SIP"; RADESYS ("ICRS", "FK5", ... as wcslib resolved it); EQUINOX.
  std::string ctype_longitude() const;
  std::string ctype_latitude() const;
  std::string radesys() const;
  double equinox() const;  // NaN if undefined
  bool equatorial() const;  // RA/DEC axes (not GLON/GLAT, ELON/ELAT, ...)
  bool has_distortion() const;
  // The cards of the header this WCS came from that define it (CTYPEi ... SIP A_p_q), unchanged:
  // written into catalogue headers so that the catalogue's x, y map to RA/Dec as in the image.
  const io::Header& cards() const { return cards_; }

 private:
  struct Impl;
  explicit Wcs(std::unique_ptr<Impl> impl, io::Header cards);
  std::unique_ptr<Impl> impl_;
  io::Header cards_;
};

// The header as FITS header text: one 80-character card per key (HIERARCH keys and values that do
// not fit one card are left out), then END.
std::string header_text(const io::Header& header);

// "RA,DEC" in degrees (RA in [0, 360), Dec in [-90, 90]); kInvalidArgument naming `option` otherwise.
SkyPosition parse_radec(const std::string& text, const std::string& option);

// Angular distance in degrees between two sky positions (haversine).
double angular_distance_deg(SkyPosition a, SkyPosition b);

}  // namespace anacal::wcs
