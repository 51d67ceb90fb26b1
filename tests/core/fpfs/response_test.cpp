// The analytic shear responses against finite differences of the measurement on analytically
// sheared images (Gaussian galaxies convolved with a Gaussian PSF, sampled consistently with the
// sampled PSF image), independent of the AnaCal catalogues.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <ostream>
#include <string>

#include "anacal/fpfs/estimator.h"
#include "anacal/fpfs/smoothstep.h"
#include "fpfs_test_util.h"

namespace anacal::fpfs {
namespace {

using testing::Cov2;
using testing::sheared_galaxy_image;

constexpr double kPsfSigma = 1.5;  // pixels
constexpr int kSize = 128;
constexpr double kDelta = 1e-4;

EstimatorOptions gaussian_options() {
  EstimatorOptions opt;
  opt.psf = testing::gaussian_psf(64, kPsfSigma);
  opt.pixel_scale = 0.2;
  opt.noise_variance = 0.01;
  return opt;
}

struct Measured {
  FpfsRow row;
  Modes modes;
};

Measured measure_at(const Estimator& est, const Cov2& gal, double g1, double g2, double yc, double xc, double flux) {
  const core::ImageD image = sheared_galaxy_image(kSize, kSize, yc, xc, gal, g1, g2, kPsfSigma, flux);
  const std::vector<Position> at = {{yc, xc}};
  ProcessOptions po;
  po.threads = 1;
  po.keep_modes = true;
  const Result r = est.process(image, Renoising::none(), &at, po);
  return {r.rows.at(0), r.modes.at(0)};
}

// |analytic - finite difference| within rel * scale + abs.
void expect_close(double analytic, double fd, double scale, const std::string& what) {
  EXPECT_NEAR(analytic, fd, 2e-6 * std::abs(scale) + 1e-10) << what << ": analytic " << analytic << ", finite difference " << fd;
}

struct Case {
  const char* name;
  double yc, xc;  // galaxy centre = forced position
  Cov2 gal;       // intrinsic covariance, pixels^2
};
void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

class ShearResponse : public ::testing::TestWithParam<Case> {};

TEST_P(ShearResponse, AnalyticMatchesFiniteDifferences) {
  const Case& c = GetParam();
  const double flux = 1000;
  EstimatorOptions opt = gaussian_options();
  // Put M00, r2 and the v_i inside their smoothstep windows so that every weight factor responds.
  const Estimator probe(opt);
  const Measured m0 = measure_at(probe, c.gal, 0, 0, c.yc, c.xc, flux);
  const double sigma0 = probe.summary().sigmas.sigma0;
  opt.fpfs.snr_min = m0.row.m00 / sigma0 + 0.3;                        // w0l in its window
  opt.fpfs.m00_max = m0.row.m00 + 0.5 * 1.6 * sigma0;                  // w0u in its window
  opt.fpfs.r2_min = 0.1;
  opt.fpfs.omega_r2 = 0.6 * (m0.row.m00 * 0.9 + m0.row.m20);           // w2 in its window
  const double v = std::min({m0.modes[kV0], m0.modes[kV1], m0.modes[kV2], m0.modes[kV3]});
  ASSERT_GT(v, 0);
  opt.fpfs.v_min = v;  // every zeta(v_i) in [1/2, 1): p >= 1/16
  opt.fpfs.omega_v = 0.9 * v;
  double p = 1;
  for (int i = 0; i < 4; ++i) p *= smoothstep(m0.modes[kV0 + i], opt.fpfs.v_min, opt.fpfs.omega_v);
  opt.fpfs.pthres = p + 0.01;  // w_det = zeta(p; pthres, 0.04) inside its window
  const Estimator est(opt);

  const Measured m = measure_at(est, c.gal, 0, 0, c.yc, c.xc, flux);
  ASSERT_GT(m.row.w, 0);
  ASSERT_LT(m.row.w, 0.9);  // not saturated: the weight derivative is exercised
  for (int comp = 1; comp <= 2; ++comp) {
    const double g1 = comp == 1 ? kDelta : 0, g2 = comp == 2 ? kDelta : 0;
    // Fourth-order central differences: the weights' smoothstep windows are narrow here, and the
    // second-order error (~ delta^2 d3w/dg3) would reach 1e-4 of dw/dg.
    const Measured p1 = measure_at(est, c.gal, g1, g2, c.yc, c.xc, flux);
    const Measured n1 = measure_at(est, c.gal, -g1, -g2, c.yc, c.xc, flux);
    const Measured p2 = measure_at(est, c.gal, 2 * g1, 2 * g2, c.yc, c.xc, flux);
    const Measured n2 = measure_at(est, c.gal, -2 * g1, -2 * g2, c.yc, c.xc, flux);
    auto fd = [&](double FpfsRow::*f) {
      return (8 * (p1.row.*f - n1.row.*f) - (p2.row.*f - n2.row.*f)) / (12 * kDelta);
    };
    auto fdm = [&](int mode) {
      return (8 * (p1.modes[mode] - n1.modes[mode]) - (p2.modes[mode] - n2.modes[mode])) / (12 * kDelta);
    };
    const std::string tag = std::string(c.name) + " g" + std::to_string(comp) + " ";
    const double m00 = m.row.m00;
    if (comp == 1) {
      expect_close(m.row.dm00_dg1, fd(&FpfsRow::m00), m00, tag + "dm00");
      expect_close(m.row.dm20_dg1, fd(&FpfsRow::m20), m00, tag + "dm20");
      expect_close(m.row.de1_dg1, fd(&FpfsRow::e1), 1, tag + "de1");
      expect_close(m.row.dq1_dg1, fd(&FpfsRow::q1), 1, tag + "dq1");
      expect_close(m.row.dw_dg1, fd(&FpfsRow::w), 1, tag + "dw");
    } else {
      expect_close(m.row.dm00_dg2, fd(&FpfsRow::m00), m00, tag + "dm00");
      expect_close(m.row.dm20_dg2, fd(&FpfsRow::m20), m00, tag + "dm20");
      expect_close(m.row.de2_dg2, fd(&FpfsRow::e2), 1, tag + "de2");
      expect_close(m.row.dq2_dg2, fd(&FpfsRow::q2), 1, tag + "dq2");
      expect_close(m.row.dw_dg2, fd(&FpfsRow::w), 1, tag + "dw");
    }
    for (int i = 0; i < 4; ++i) {
      const int d = (comp == 1 ? kDV0Dg1 : kDV0Dg2) + i;
      expect_close(m.modes[d], fdm(kV0 + i), m.modes[kV0 + i], tag + std::string(mode_name(d)));
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    Gaussians, ShearResponse,
    ::testing::Values(Case{"round_on_pixel", 64, 64, {4.0, 4.0, 0.0}},
                      Case{"elliptical_on_pixel", 64, 64, {6.0, 3.0, 1.2}},
                      Case{"elliptical_subpixel", 64.3, 63.65, {5.0, 3.5, -0.8}},
                      Case{"compact_subpixel", 63.8, 64.45, {1.5, 2.2, 0.4}}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(ShapeletModes, SignsAndPointSourceValues) {
  const Estimator est(gaussian_options());
  // Elongated along x (columns): e1 > 0, e2 ~ 0; along x = y: e2 > 0.
  const Measured along_x = measure_at(est, {8.0, 2.0, 0.0}, 0, 0, 64, 64, 1000);
  EXPECT_GT(along_x.row.e1, 0.05);
  EXPECT_NEAR(along_x.row.e2, 0, 1e-12);
  const Measured diagonal = measure_at(est, {5.0, 5.0, 3.0}, 0, 0, 64, 64, 1000);
  EXPECT_GT(diagonal.row.e2, 0.05);
  EXPECT_NEAR(diagonal.row.e1, 0, 1e-12);

  // A point source (the PSF itself): flux = 2 pi sigma_h^2 M00 is exact and M00 + M20 = 0.
  const double flux = 250;
  const Measured point = measure_at(est, {1e-8, 1e-8, 0.0}, 0, 0, 64, 64, flux);
  EXPECT_NEAR(point.row.flux, flux, 1e-5 * flux);
  EXPECT_NEAR(point.row.m00 + point.row.m20, 0, 1e-5 * point.row.m00);
  EXPECT_NEAR(point.row.snr, point.row.m00 / est.summary().sigmas.sigma0, 1e-12 * point.row.snr);

  // An extended Gaussian: M00 = F / (2 pi (sigma_g^2 + sigma_h^2)) in flux/arcsec^2.
  const double sg = 2.0;  // pixels
  const Measured ext = measure_at(est, {sg * sg, sg * sg, 0.0}, 0, 0, 64, 64, flux);
  const double sh = 0.52, s = 0.2;
  EXPECT_NEAR(ext.row.m00, flux / (2 * std::numbers::pi * (sg * sg * s * s + sh * sh)), 1e-5 * ext.row.m00);
}

}  // namespace
}  // namespace anacal::fpfs
