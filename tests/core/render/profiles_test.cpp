// Shear helpers and the profile algebra: S(g), lens, shear(q, beta), GalSim's singular values,
// transforms (F'(k) = |det J| F(J^T k) e^{-ik.x0}, maxk/stepk rules, collapse), sums,
// convolutions, the exponential's GalSim numbers, and the galaxy model's structure.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "anacal/core/error.h"
#include "anacal/psf/gaussian.h"
#include "anacal/psf/moffat.h"
#include "anacal/render/galaxy.h"
#include "anacal/render/profiles.h"
#include "anacal/render/shear.h"

namespace anacal::render {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(Shear, MatricesAndConventions) {
  const Jacobian s = shear_matrix(0.3, -0.2);
  EXPECT_NEAR(s.det(), 1.0, 1e-15);
  EXPECT_EQ(s.b, s.c);
  EXPECT_GT(s.a, s.d);  // g1 > 0 stretches along x
  const Jacobian l = lens_matrix(0.1, 0.05, 1.3);
  EXPECT_NEAR(l.det(), 1.3, 1e-14);
  // |g| = (1 - q)/(1 + q) at angle beta: singular values sqrt((1 + g)/(1 - g)) and inverse.
  const Shear g = shear_from_axis_ratio(0.5, kPi / 6);
  EXPECT_NEAR(std::hypot(g.g1, g.g2), 1.0 / 3.0, 1e-15);
  EXPECT_NEAR(g.g1, std::cos(kPi / 3) / 3, 1e-15);
  double q = 0, beta = 0;
  axis_ratio_from_shear(g, q, beta);
  EXPECT_NEAR(q, 0.5, 1e-15);
  EXPECT_NEAR(beta, kPi / 6, 1e-15);
  const SingularValues sv = singular_values(shear_matrix(g.g1, g.g2));
  EXPECT_NEAR(sv.major, std::sqrt(2.0), 1e-14);
  EXPECT_NEAR(sv.minor, std::sqrt(0.5), 1e-14);
  const Jacobian r = rotation_matrix(kPi / 2);
  EXPECT_NEAR(r.c, 1.0, 1e-15);  // x axis -> y axis (counter-clockwise)
  EXPECT_THROW(shear_matrix(0.8, 0.6), core::Error);
  EXPECT_THROW(lens_matrix(0.1, 0.1, 0.0), core::Error);
  EXPECT_THROW(shear_from_axis_ratio(0.0, 0.0), core::Error);
}

TEST(Exponential, GalSimNumbers) {
  const Exponential e(0.5, 3.0);
  const double r0 = 0.5 / 1.6783469900166605;
  EXPECT_NEAR(e.maxk(), 10.0 / r0, 1e-12);
  EXPECT_NEAR(e.stepk(), kPi / (5 * 0.5), 1e-12);  // 5 hlr beats R_fold = 7.4 r0
  EXPECT_NEAR(e.kvalue(0, 0).real(), 3.0, 1e-15);
  const double k = 2.0;
  EXPECT_NEAR(e.kvalue(k, 0).real(), 3.0 * std::pow(1 + k * k * r0 * r0, -1.5), 1e-15);
  // Cut to 0 where (1 + k^2 r0^2)^-1.5 < kvalue_accuracy.
  const double kcut = std::sqrt(std::pow(1e-5, -2.0 / 3.0) - 1.0) / r0;
  EXPECT_GT(e.kvalue(kcut * 0.999, 0).real(), 0.0);
  EXPECT_EQ(e.kvalue(kcut * 1.001, 0).real(), 0.0);
  // xvalue integrates to the flux: 2 pi ∫ I r dr.
  double sum = 0;
  for (double r = 0.00005; r < 40 * r0; r += 0.0001) sum += 2 * kPi * r * e.xvalue(r, 0) * 0.0001;
  EXPECT_NEAR(sum, 3.0, 1e-6);
  EXPECT_THROW(Exponential(0.0), core::Error);
  EXPECT_THROW(Exponential(-1.0), core::Error);
}

TEST(Transform, KValuesFluxAndGalSimRules) {
  const auto e = std::make_shared<Exponential>(0.4, 2.0);
  const Jacobian j = lens_matrix(0.2, -0.1, 1.5);
  const Transform t(e, j, 0.3, -0.2, 1.0);
  EXPECT_NEAR(t.flux(), 2.0 * 1.5, 1e-14);
  const double kx = 1.7, ky = -0.6;
  const std::complex<double> want = 1.5 * e->kvalue(j.a * kx + j.c * ky, j.b * kx + j.d * ky) * std::polar(1.0, -(kx * 0.3 - ky * 0.2));
  EXPECT_NEAR(std::abs(t.kvalue(kx, ky) - want), 0.0, 1e-14);
  const SingularValues sv = singular_values(j);
  EXPECT_NEAR(t.maxk(), e->maxk() / sv.minor, 1e-12);
  EXPECT_NEAR(t.stepk(), kPi / (kPi / (e->stepk() / sv.major) + std::hypot(0.3, 0.2)), 1e-12);
  EXPECT_FALSE(t.real_k());
  // Bulk line evaluation equals point evaluation, complex (shifted) and real paths.
  const KLine line{0.2, -1.0, 0.35, 0.1, 9};
  std::vector<std::complex<double>> bulk(9);
  t.add_k(line, 2.0, bulk.data());
  for (int i = 0; i < 9; ++i)
    EXPECT_NEAR(std::abs(bulk[i] - 2.0 * t.kvalue(line.kx0 + i * line.dkx, line.ky0 + i * line.dky)), 0.0, 1e-13);
  const Transform centred(e, j);
  std::vector<double> real(9, 1.0);
  centred.add_k_real(line, 1.0, real.data());
  for (int i = 0; i < 9; ++i)
    EXPECT_NEAR(real[i] - 1.0, centred.kvalue(line.kx0 + i * line.dkx, line.ky0 + i * line.dky).real(), 1e-14);
  // x: I'(x) = I(J^-1 (x - x0)).
  EXPECT_NEAR(t.xvalue(0.3, -0.2), e->xvalue(0, 0), 1e-12);
  EXPECT_THROW(Transform(e, Jacobian{1, 1, 1, 1}), core::Error);
}

// GalSim collapses a transform of a transform; stepk then uses the singular values of the
// product, which are not the products of the singular values.
TEST(Transform, NestedTransformsCollapseLikeGalSim) {
  const auto e = std::make_shared<Exponential>(0.3, 1.0);
  const KProfilePtr sheared = shear(e, 0.3, -0.1);
  const KProfilePtr lensed = lens(sheared, 0.15, 0.1, 1.3);
  const auto* t = dynamic_cast<const Transform*>(lensed.get());
  ASSERT_NE(t, nullptr);
  EXPECT_EQ(t->original().get(), e.get());
  const Jacobian both = lens_matrix(0.15, 0.1, 1.3) * shear_matrix(0.3, -0.1);
  EXPECT_NEAR(t->jacobian().a, both.a, 1e-15);
  EXPECT_NEAR(lensed->stepk(), e->stepk() / singular_values(both).major, 1e-13);
  // The offsets combine as J2 x1 + x2.
  const KProfilePtr shifted = transform(transform(e, shear_matrix(0.1, 0.0), 1.0, 0.0), rotation_matrix(kPi / 2), 0.0, 0.5);
  const auto* ts = dynamic_cast<const Transform*>(shifted.get());
  EXPECT_NEAR(ts->offset_x(), 0.0, 1e-15);
  EXPECT_NEAR(ts->offset_y(), 1.5, 1e-15);
}

TEST(SumAndConvolution, CombinationRules) {
  const auto a = std::make_shared<Exponential>(0.3, 2.0);
  const auto b = std::make_shared<DeVaucouleurs>(0.2, 1.0);
  const auto p = as_kprofile(std::make_shared<psf::Moffat>(psf::Moffat::from_fwhm(2.5, 0.8)));
  const Sum s({a, b});
  EXPECT_NEAR(s.flux(), 3.0, 1e-15);
  EXPECT_EQ(s.maxk(), std::max(a->maxk(), b->maxk()));
  EXPECT_EQ(s.stepk(), std::min(a->stepk(), b->stepk()));
  EXPECT_TRUE(s.real_k());
  EXPECT_NEAR(std::abs(s.kvalue(1.0, 2.0) - (a->kvalue(1.0, 2.0) + b->kvalue(1.0, 2.0))), 0.0, 1e-15);
  const Convolution c({a, p});
  EXPECT_EQ(c.maxk(), std::min(a->maxk(), p->maxk()));
  EXPECT_NEAR(c.stepk(), 1.0 / std::sqrt(1.0 / (a->stepk() * a->stepk()) + 1.0 / (p->stepk() * p->stepk())), 1e-14);
  EXPECT_NEAR(std::abs(c.kvalue(1.0, 2.0) - a->kvalue(1.0, 2.0) * p->kvalue(1.0, 2.0)), 0.0, 1e-15);
  std::vector<double> row(5, 0.0);
  c.add_k_real({0.0, 0.5, 0.7, 0.0, 5}, 1.0, row.data());
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(row[i], c.kvalue(0.7 * i, 0.5).real(), 1e-15);
  EXPECT_TRUE(p->real_k());
  EXPECT_THROW(Sum({}), core::Error);
  EXPECT_THROW(Convolution({}), core::Error);
}

TEST(GalaxyModel, StructureFluxAndValidation) {
  GalaxySpec g;
  EXPECT_EQ(make_galaxy(g), nullptr);  // no flux
  g.flux_disk = 10;
  g.hlr_disk = 0.3;
  g.e1_disk = 0.2;
  g.mu = 1.2;
  g.g1 = 0.05;
  // One component: shape and lensing collapse into one transform of the exponential.
  const KProfilePtr one = make_galaxy(g);
  const auto* t = dynamic_cast<const Transform*>(one.get());
  ASSERT_NE(t, nullptr);
  EXPECT_NE(dynamic_cast<const Exponential*>(t->original().get()), nullptr);
  EXPECT_NEAR(one->flux(), 12.0, 1e-13);
  // Several: a lensed sum of individually sheared components.
  g.flux_bulge = 5;
  g.hlr_bulge = 0.1;
  g.flux_point = 1;
  const KProfilePtr three = make_galaxy(g);
  const auto* ts = dynamic_cast<const Transform*>(three.get());
  ASSERT_NE(ts, nullptr);
  const auto* sum = dynamic_cast<const Sum*>(ts->original().get());
  ASSERT_NE(sum, nullptr);
  EXPECT_EQ(sum->components().size(), 3u);
  EXPECT_NEAR(three->flux(), 1.2 * 16, 1e-12);
  // The point source is a Gaussian of sigma 1e-4".
  const psf::Gaussian point(kPointSourceSigma, 1.0);
  EXPECT_NEAR(sum->components()[2]->stepk(), point.stepk(), 1e-9 * point.stepk());
  EXPECT_NO_THROW(validate(g, "row 1"));
  g.e2_bulge = 1.0;
  EXPECT_THROW(validate(g, "row 1"), core::Error);
}

}  // namespace
}  // namespace anacal::render
