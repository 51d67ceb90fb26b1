#include "anacal/lensing/lens_equation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "anacal/core/error.h"

namespace anacal::lensing {
namespace {

constexpr double kZl = 0.25, kZs = 1.0;

double residual(const NfwLens& lens, double theta, double beta) { return theta - lens.alpha(theta) - beta; }

// θ where κ(θ) = 1, by bisection (κ decreases with θ).
double kappa_one_radius(const NfwLens& lens) {
  double lo = 1e-6, hi = 100;
  for (int i = 0; i < 200; ++i) {
    const double mid = std::sqrt(lo * hi);
    (lens.kappa(mid) > 1 ? lo : hi) = mid;
  }
  return lo;
}

TEST(LensEquation, PrimaryImagesOfTheSimulationSpec) {
  // docs/design/simulation.md §3.1, 1e15 / 3.95: β = 10/15/20/30/60″ -> θ = 22.44/29.15/35.45/47.29/80.11″.
  const NfwLens lens = NfwHalo(1e15, 3.95, kZl, kZs).lens();
  const double theta_e = einstein_radius(lens);
  const std::pair<double, double> cases[] = {{10, 22.44}, {15, 29.15}, {20, 35.45}, {30, 47.29}, {60, 80.11}};
  double worst = 0;
  for (const auto& [beta, expected] : cases) {
    const std::optional<double> theta = primary_image_radius(lens, beta);
    ASSERT_TRUE(theta.has_value()) << beta;
    EXPECT_NEAR(*theta, expected, 0.005) << beta;
    EXPECT_GT(*theta, theta_e);
    const double r = std::abs(residual(lens, *theta, beta));
    worst = std::max(worst, r);
    EXPECT_LT(r, 1e-10) << beta;
  }
  std::cout << "[ accuracy ] lens equation worst residual " << worst << " arcsec\n";
  EXPECT_NEAR(kappa_one_radius(lens), 2.76, 0.005);
  EXPECT_NEAR(lens.mean_kappa(theta_e), 1.0, 1e-12);
}

TEST(LensEquation, ResidualTinyOverAWideRangeAndMonotonic) {
  for (const auto& [mass, c] : {std::pair{1e14, 4.25}, std::pair{5e14, 3.88}, std::pair{1.1e15, 3.95}}) {
    const NfwLens lens = NfwHalo(mass, c, kZl, kZs).lens();
    const double theta_e = einstein_radius(lens);
    double previous = 0;
    for (int i = 0; i <= 120; ++i) {
      const double beta = std::pow(10.0, -4.0 + i * 0.06);  // 1e-4 ... ~1.6e3 arcsec
      const double theta = primary_image_radius(lens, beta).value();
      EXPECT_LT(std::abs(residual(lens, theta, beta)), 1e-10) << mass << " beta " << beta;
      EXPECT_GT(theta, theta_e) << mass << " beta " << beta;
      EXPECT_GT(theta, previous);
      // The image is outside the critical curve on the source side: det A > 0 there... except
      // right at θ_E, where μ diverges; the radial eigenvalue 1 − κ + γ_t is positive.
      const RadialLensing r = lens.radial(theta);
      EXPECT_GT(1 - r.kappa + r.gamma_t, 0) << mass << " beta " << beta;
      previous = theta;
    }
  }
  // κ reaches 1 only at θ ≈ 0.04″ for 1e14 (docs/design/simulation.md §3.1).
  EXPECT_NEAR(kappa_one_radius(NfwHalo(1e14, 4.25, kZl, kZs).lens()), 0.04, 0.01);
}

TEST(LensEquation, TwoDimensionalSourceAndEdgeCases) {
  const NfwLens lens = NfwHalo(1e15, 3.95, kZl, kZs).lens();
  const std::optional<ImagePosition> im = primary_image(lens, 6.0, -8.0);  // β = 10″
  ASSERT_TRUE(im.has_value());
  EXPECT_NEAR(std::hypot(im->x, im->y), 22.44, 0.005);
  EXPECT_NEAR(im->x / im->y, 6.0 / -8.0, 1e-14);  // along β̂, same side
  EXPECT_GT(im->x, 0);
  // The 2-D lens equation holds: β = θ − α(θ).
  const LensingValues v = lens.at(im->x, im->y);
  EXPECT_NEAR(im->x - v.alpha_x, 6.0, 1e-10);
  EXPECT_NEAR(im->y - v.alpha_y, -8.0, 1e-10);

  EXPECT_FALSE(primary_image_radius(lens, 0.0).has_value());
  EXPECT_FALSE(primary_image(lens, 0.0, 0.0).has_value());
  EXPECT_THROW(primary_image_radius(lens, -1.0), core::Error);
  EXPECT_THROW(primary_image_radius(lens, std::nan("")), core::Error);
  EXPECT_THROW(primary_image(lens, std::numeric_limits<double>::infinity(), 0), core::Error);
}

}  // namespace
}  // namespace anacal::lensing
