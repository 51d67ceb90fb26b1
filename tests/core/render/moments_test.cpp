// Flux, centroid and second moments of rendered galaxies against their analytic values:
// Q_total = J Q_gal J^T + Q_psf + Q_pixel (1/12 px^2), with Q_gal the flux-weighted component
// moments (exponential <x^2> = 3 r0^2, de Vaucouleurs <x^2> = Gamma(16)/(2 Gamma(8)) r0^2, each
// through its own S(e)). A Gaussian PSF (sigma 0.5") makes the sampled moments equal the
// continuous ones (its transform is e^-31 at the Nyquist frequency), and 'full' images large
// enough to hold the de Vaucouleurs tails (moments converge only ~600 hlr out) make them exact.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>

#include "anacal/psf/gaussian.h"
#include "anacal/render/devaucouleurs_ft.h"
#include "anacal/render/galaxy.h"
#include "anacal/render/renderer.h"
#include "render_test_util.h"

namespace anacal::render {
namespace {

constexpr double kScale = 0.2, kPsfSigma = 0.5;

struct Q {
  double xx = 0, xy = 0, yy = 0;
};

Q transformed(const Jacobian& j, const Q& q) {  // J Q J^T
  const double a = j.a, b = j.b, c = j.c, d = j.d;
  const double t11 = a * q.xx + b * q.xy, t12 = a * q.xy + b * q.yy, t21 = c * q.xx + d * q.xy, t22 = c * q.xy + d * q.yy;
  return {t11 * a + t12 * b, t11 * c + t12 * d, t21 * c + t22 * d};
}

struct Expected {
  double flux = 0;
  Q q;  // pixel^2
};

Expected analytic(const GalaxySpec& g) {
  double f = 0;
  Q sum;
  const auto add = [&](double flux, double x2, double e1, double e2) {
    const Q c = transformed(shear_matrix(e1, e2), {x2, 0, x2});
    sum.xx += flux * c.xx;
    sum.xy += flux * c.xy;
    sum.yy += flux * c.yy;
    f += flux;
  };
  if (g.flux_disk > 0) {
    const double r0 = g.hlr_disk / Exponential::kHlrOverR0;
    add(g.flux_disk, 3 * r0 * r0, g.e1_disk, g.e2_disk);
  }
  if (g.flux_bulge > 0) {
    const double r0 = g.hlr_bulge / std::pow(devaucouleurs::b(), 4);
    add(g.flux_bulge, std::tgamma(16.0) / (2 * std::tgamma(8.0)) * r0 * r0, g.e1_bulge, g.e2_bulge);
  }
  if (g.flux_point > 0) add(g.flux_point, kPointSourceSigma * kPointSourceSigma, 0, 0);
  const Q gal = transformed(lens_matrix(g.g1, g.g2, g.mu), {sum.xx / f, sum.xy / f, sum.yy / f});
  const double s2 = kScale * kScale, psf2 = kPsfSigma * kPsfSigma;
  return {g.mu * f, {(gal.xx + psf2) / s2 + 1.0 / 12.0, gal.xy / s2, (gal.yy + psf2) / s2 + 1.0 / 12.0}};
}

void check(const GalaxySpec& spec, int size, const GSParams& gsparams, double q_tolerance, const char* label) {
  const auto psf = std::make_shared<psf::Gaussian>(kPsfSigma, 1.0, gsparams);
  const Renderer renderer(psf, {kScale, psf::DrawMethod::kAuto});
  const KProfilePtr gal = make_galaxy(spec, gsparams);
  core::ImageD image(size, size);
  renderer.draw_full(*gal, spec.x, spec.y, image);
  const testing::Moments m = testing::moments(image);
  const Expected e = analytic(spec);
  std::printf("%s: flux %.1e, centroid %.1e %.1e px, Qxx %.1e Qyy %.1e Qxy %.1e (relative)\n", label, m.sum / e.flux - 1,
              m.cx - spec.x, m.cy - spec.y, m.qxx / e.q.xx - 1, m.qyy / e.q.yy - 1, (m.qxy - e.q.xy) / e.q.xx);
  EXPECT_NEAR(m.sum, e.flux, 1e-5 * e.flux);
  EXPECT_NEAR(m.cx, spec.x, 1e-5);
  EXPECT_NEAR(m.cy, spec.y, 1e-5);
  EXPECT_NEAR(m.qxx, e.q.xx, q_tolerance * e.q.xx);
  EXPECT_NEAR(m.qyy, e.q.yy, q_tolerance * e.q.yy);
  EXPECT_NEAR(m.qxy, e.q.xy, q_tolerance * e.q.xx);
}

// GalSim's quartic low-k series for the Sersic (error up to kvalue_accuracy at its switch point)
// puts a faint, very broad error component into de Vaucouleurs images that moments over a
// thousand-pixel box pick up; a tighter kvalue_accuracy moves the switch down and removes it.
GSParams tight() {
  GSParams g;
  g.kvalue_accuracy = 1e-10;
  return g;
}

TEST(AnalyticMoments, LensedShearedExponential) {
  GalaxySpec s;
  s.x = 128.37;
  s.y = 127.71;
  s.flux_disk = 100;
  s.hlr_disk = 0.3;
  s.e1_disk = 0.3;
  s.e2_disk = -0.1;
  s.g1 = 0.15;
  s.g2 = 0.10;
  s.mu = 1.3;
  check(s, 256, GSParams{}, 1e-5, "exponential");
}

TEST(AnalyticMoments, LensedShearedDeVaucouleurs) {
  GalaxySpec s;
  s.x = 512.2;
  s.y = 511.6;
  s.flux_bulge = 50;
  s.hlr_bulge = 0.06;
  s.e1_bulge = -0.2;
  s.e2_bulge = 0.15;
  s.g1 = 0.05;
  s.g2 = -0.03;
  s.mu = 1.1;
  check(s, 1024, tight(), 1e-5, "de Vaucouleurs");
  // Default GSParams: flux and centroid as exact; GalSim's series error shows in Q at ~1e-3 on
  // this 1024-pixel box (not on a normal stamp).
  check(s, 1024, GSParams{}, 5e-3, "de Vaucouleurs, default GSParams");
}

TEST(AnalyticMoments, BulgePlusDiskPlusPointSource) {
  GalaxySpec s;
  s.x = 511.9;
  s.y = 512.45;
  s.flux_disk = 60;
  s.hlr_disk = 0.2;
  s.e1_disk = 0.25;
  s.e2_disk = 0.2;
  s.flux_bulge = 30;
  s.hlr_bulge = 0.06;
  s.e1_bulge = -0.1;
  s.e2_bulge = 0.05;
  s.flux_point = 10;
  s.g1 = -0.08;
  s.g2 = 0.12;
  s.mu = 1.25;
  check(s, 1024, tight(), 1e-5, "bulge + disk + point");
}

// Q -> J Q J^T: lensing the same galaxy changes its PSF- and pixel-free moments by exactly J.
TEST(AnalyticMoments, SecondMomentsTransformUnderTheJacobian) {
  GalaxySpec s;
  s.x = 128.0;
  s.y = 128.0;
  s.flux_disk = 10;
  s.hlr_disk = 0.25;
  s.e1_disk = -0.2;
  s.e2_disk = 0.3;
  const auto psf = std::make_shared<psf::Gaussian>(kPsfSigma);
  const Renderer renderer(psf, {kScale, psf::DrawMethod::kAuto});
  const auto measure = [&](const GalaxySpec& g) {
    core::ImageD image(256, 256);
    renderer.draw_full(*make_galaxy(g), g.x, g.y, image);
    testing::Moments m = testing::moments(image);
    const double extra = kPsfSigma * kPsfSigma / (kScale * kScale) + 1.0 / 12.0;
    m.qxx -= extra;
    m.qyy -= extra;
    return m;
  };
  const testing::Moments before = measure(s);
  s.g1 = 0.12;
  s.g2 = -0.07;
  s.mu = 1.4;
  const testing::Moments after = measure(s);
  const Q want = transformed(lens_matrix(s.g1, s.g2, s.mu), {before.qxx, before.qxy, before.qyy});
  EXPECT_NEAR(after.sum, 1.4 * before.sum, 1e-9 * after.sum);
  EXPECT_NEAR(after.qxx, want.xx, 1e-7 * want.xx);
  EXPECT_NEAR(after.qyy, want.yy, 1e-7 * want.yy);
  EXPECT_NEAR(after.qxy, want.xy, 1e-7 * want.xx);
}

}  // namespace
}  // namespace anacal::render
