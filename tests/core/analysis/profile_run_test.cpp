// The request layer of the profile (what `anacal-cli profile`, `fit catalog` and the server share):
// prepare/compute equal the direct sums, settings and outputs are refused with messages naming
// the option, the files are written, and galaxy_model(run) is the model file read back bit for bit.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <unistd.h>
#include <vector>

#include "anacal/analysis/model.h"
#include "anacal/analysis/profile_io.h"
#include "anacal/analysis/profile_run.h"
#include "anacal/core/error.h"
#include "anacal/core/random.h"
#include "anacal/io/table.h"
#include "anacal/lensing/nfw.h"
#include "anacal/psf/moffat.h"
#include "anacal/render/renderer.h"
#include "anacal/sim/field.h"
#include "anacal/sim/source_lensing.h"
#include "temp_dir.h"

namespace anacal::analysis {
namespace {

using anacal::testing::TempDir;  // tests/support/temp_dir.h

// A catalogue of n sources scattered over a 600 × 600 px image with tangential-ish shapes.
std::string write_catalogue(const TempDir& dir, const std::string& name, int n, std::uint64_t seed) {
  core::Rng rng(seed);
  std::vector<double> x, y, e1, e2, de1, de2, w, dw1, dw2;
  for (int i = 0; i < n; ++i) {
    x.push_back(600 * rng.uniform());
    y.push_back(600 * rng.uniform());
    e1.push_back(0.3 * (rng.uniform() - 0.5));
    e2.push_back(0.3 * (rng.uniform() - 0.5));
    de1.push_back(0.6 + 0.2 * rng.uniform());
    de2.push_back(0.6 + 0.2 * rng.uniform());
    w.push_back(0.5 + 0.5 * rng.uniform());
    dw1.push_back(0.1 * (rng.uniform() - 0.5));
    dw2.push_back(0.1 * (rng.uniform() - 0.5));
  }
  io::Table t;
  t.add("x", x), t.add("y", y);
  t.add("fpfs_e1", e1), t.add("fpfs_e2", e2), t.add("fpfs_de1_dg1", de1), t.add("fpfs_de2_dg2", de2);
  t.add("fpfs_w", w), t.add("fpfs_dw_dg1", dw1), t.add("fpfs_dw_dg2", dw2);
  t.header().set("PIXSCALE", 0.2);
  const std::string path = dir.file(name);
  io::write_fits_table(path, t);
  return path;
}

std::string error_of(const std::function<void()>& f, core::ErrorCode want = core::ErrorCode::kInvalidArgument) {
  try {
    f();
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), want) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no error";
  return "";
}

ProfileRequest request(const std::vector<std::string>& cats) {
  ProfileRequest q;
  q.catalogues = cats;
  q.center = LensCenter{299.5, 299.5};
  q.bins = "linear:10:60:4";
  return q;
}

TEST(ProfileRun, EqualsTheDirectSums) {
  TempDir dir;
  const std::vector<std::string> cats = {write_catalogue(dir, "a.fits", 400, 1), write_catalogue(dir, "b.fits", 400, 2)};
  ProfileRequest q = request(cats);
  q.sectors = 3;
  const ProfileRun run = run_profile(q);
  EXPECT_EQ(run.errors.method, ErrorMethod::kJackknife);  // auto: 6 units
  ASSERT_EQ(run.parts.size(), 6u);
  EXPECT_EQ(run.names[4], "b.fits#sector1");
  const RadialBins bins({10, 22.5, 35, 47.5, 60});
  EXPECT_EQ(run.bins, bins);
  std::vector<ProfileSums> direct;
  for (const auto& c : cats) {
    auto s = catalogue_sector_sums(SourceColumns::from_table(io::read_fits_table(c), c), *q.center, bins, 3);
    for (auto& u : s) direct.push_back(u);
  }
  ASSERT_EQ(direct.size(), run.parts.size());
  for (std::size_t k = 0; k < direct.size(); ++k) EXPECT_TRUE(direct[k] == run.parts[k]) << k;
  const Profile p = estimate_profile(direct, ErrorOptions::parse("jackknife"));
  for (std::size_t b = 0; b < 4; ++b) {
    EXPECT_EQ(run.profile.bins[b].g_t, p.bins[b].g_t);
    EXPECT_EQ(run.profile.bins[b].g_t_err, p.bins[b].g_t_err);
  }
  EXPECT_EQ(run.profile.cov_t, p.cov_t);
  EXPECT_EQ(run.rows, 800);
}

TEST(ProfileRun, SettingsAreCheckedBeforeReading) {
  ProfileRequest q = request({"/nonexistent/a.fits"});
  q.center.reset();
  EXPECT_NE(error_of([&] { prepare_profile(q); }).find("--center X,Y is required"), std::string::npos);
  q = request({});
  EXPECT_NE(error_of([&] { prepare_profile(q); }).find("needs catalogues or --sums"), std::string::npos);
  q = request({"/nonexistent/a.fits"});
  q.bins_unit = "mpc";
  EXPECT_NE(error_of([&] { prepare_profile(q); }).find("--bins-unit mpc needs --z-lens"), std::string::npos);
  q = request({"/nonexistent/a.fits", "/nonexistent/b.fits", "/nonexistent/c.fits"});
  q.group_size = 2;
  EXPECT_NE(error_of([&] { prepare_profile(q); }).find("--group-size 2 does not divide the 3"), std::string::npos);
  q = request({"/nonexistent/a.fits"});
  q.pixel_scale = -1;
  EXPECT_NE(error_of([&] { prepare_profile(q); }).find("--pixel-scale"), std::string::npos);
  // Valid settings: nothing is read yet, so the missing file only matters in compute_profile.
  ProfileRun run = prepare_profile(request({"/nonexistent/a.fits"}));
  EXPECT_EQ(run.errors.method, ErrorMethod::kShapeNoise);  // auto with one unit
  ProfileOutputs out;
  out.profile = "/nonexistent/p.csv";
  out.covariance = "/nonexistent/c.csv";
  EXPECT_NE(error_of([&] { check_profile_outputs(run, out); }).find("--covariance-out needs --errors jackknife"),
            std::string::npos);
  EXPECT_ANY_THROW(compute_profile(run));
  EXPECT_NE(error_of([] { parse_lens_center("1,x"); }).find("--center '1,x'"), std::string::npos);
  EXPECT_EQ(parse_lens_center("12.5,-3").y, -3.0);
}

TEST(ProfileRun, WritesTheFilesAndTheModelReadsBackExactly) {
  TempDir dir;
  const std::vector<std::string> cats = {write_catalogue(dir, "a.fits", 500, 3), write_catalogue(dir, "b.fits", 500, 4)};
  const ProfileRun run = run_profile(request(cats));
  ProfileOutputs out;
  out.profile = dir.file("p.csv");
  out.model = dir.file("p.csv.model");
  out.covariance = dir.file("cov.csv");
  out.sums = dir.file("p.sums");
  check_profile_outputs(run, out);
  write_profile_outputs(run, out);
  for (const auto& f : {out.profile, out.model, out.covariance, out.sums}) EXPECT_TRUE(std::filesystem::exists(f)) << f;
  EXPECT_NE(error_of([&] { check_profile_outputs(run, out); }, core::ErrorCode::kAlreadyExists).find("p.csv exists"),
            std::string::npos);
  const CsvTable t = read_csv_table(out.profile);
  EXPECT_EQ(t.meta.at("model"), "p.csv.model");
  EXPECT_EQ(t.meta.at("covariance"), "cov.csv");
  EXPECT_EQ(t.meta.at("catalogues"), "a.fits, b.fits");
  const std::vector<double> g = t.column("g_t");
  for (std::size_t b = 0; b < g.size(); ++b) EXPECT_EQ(g[b], run.profile.bins[b].g_t);
  EXPECT_EQ(read_covariance_csv(out.covariance, 4).values, run.profile.cov_t);

  const ProfileModel file = read_model_csv(out.model), mine = galaxy_model(run);
  ASSERT_EQ(file.num_bins(), mine.num_bins());
  const lensing::NfwLens lens(20.0, 0.3);
  std::vector<double> a(4), b(4);
  file.predict(lens, a);
  mine.predict(lens, b);
  EXPECT_EQ(a, b);
  // A pure merge of the sums file takes its bins from it and gives the same profile.
  ProfileRequest merge;
  merge.sums_files = {out.sums};
  merge.bins_given = false;
  const ProfileRun again = run_profile(merge);
  EXPECT_EQ(again.profile.cov_t, run.profile.cov_t);
}


// FPFS catalogue columns of n sources (the columns SourceColumns reads).
struct CatalogueColumns {
  std::vector<double> x, y, e1, e2, de1, de2, w, dw1, dw2;
};

CatalogueColumns random_columns(int n, std::uint64_t seed) {
  core::Rng rng(seed);
  CatalogueColumns c;
  for (int i = 0; i < n; ++i) {
    c.x.push_back(600 * rng.uniform());
    c.y.push_back(600 * rng.uniform());
    c.e1.push_back(0.3 * (rng.uniform() - 0.5));
    c.e2.push_back(0.3 * (rng.uniform() - 0.5));
    c.de1.push_back(0.6 + 0.2 * rng.uniform());
    c.de2.push_back(0.6 + 0.2 * rng.uniform());
    c.w.push_back(0.5 + 0.5 * rng.uniform());
    c.dw1.push_back(0.1 * (rng.uniform() - 0.5));
    c.dw2.push_back(0.1 * (rng.uniform() - 0.5));
  }
  return c;
}

// The exact scene twin as core/sim makes it (rotation 1): each position turned by +90 degrees
// about the centre with the simulator's own rotate_quarter_turns, each shape turned by 90 degrees
// (a spin-2 quantity changes sign; the responses de_i/dg_i stay, dw/dg_i change sign).
CatalogueColumns scene_twin(CatalogueColumns c, double cx, double cy) {
  for (std::size_t i = 0; i < c.x.size(); ++i) {
    sim::rotate_quarter_turns(c.x[i], c.y[i], cx, cy, 1);
    c.e1[i] = -c.e1[i], c.e2[i] = -c.e2[i], c.dw1[i] = -c.dw1[i], c.dw2[i] = -c.dw2[i];
  }
  return c;
}

std::string write_columns(const TempDir& dir, const std::string& name, const CatalogueColumns& c) {
  io::Table t;
  t.add("x", c.x), t.add("y", c.y);
  t.add("fpfs_e1", c.e1), t.add("fpfs_e2", c.e2), t.add("fpfs_de1_dg1", c.de1), t.add("fpfs_de2_dg2", c.de2);
  t.add("fpfs_w", c.w), t.add("fpfs_dw_dg1", c.dw1), t.add("fpfs_dw_dg2", c.dw2);
  t.header().set("PIXSCALE", 0.2);
  const std::string path = dir.file(name);
  io::write_fits_table(path, t);
  return path;
}

// True if every unit holds exactly the galaxies of the first catalogue's sector k and their twins:
// per bin twice the count, twice Σ e_T and Σ R_T of that sector (twins keep e_T and R_T).
::testing::AssertionResult units_hold_galaxies_with_their_twins(const std::vector<ProfileSums>& units,
                                                                const std::vector<ProfileSums>& first) {
  if (units.size() != first.size()) return ::testing::AssertionFailure() << units.size() << " units";
  for (std::size_t k = 0; k < units.size(); ++k)
    for (std::size_t b = 0; b < units[k].size(); ++b) {
      const BinSums &u = units[k].bin(b), &f = first[k].bin(b);
      if (u.count != 2 * f.count)
        return ::testing::AssertionFailure() << "unit " << k << " bin " << b << ": " << u.count << " sources, "
                                             << f.count << " in the first catalogue's sector";
      if (std::abs(u.e_t.value() - 2 * f.e_t.value()) > 1e-9 || std::abs(u.r_t.value() - 2 * f.r_t.value()) > 1e-9)
        return ::testing::AssertionFailure() << "unit " << k << " bin " << b << ": sums of e_T or R_T differ";
    }
  return ::testing::AssertionSuccess();
}

TEST(ProfileRun, SceneTwinsAndTheirGalaxiesShareAResamplingUnit) {
  // Protects the jackknife of a 90-degree scene pair (issue 13 §5): a galaxy and its twin carry
  // the same shape noise, so they must be deleted together. The twin of a galaxy in sector k lies
  // in sector k + N/4 of its own catalogue; --twins scene turns the second catalogue's sectors
  // with its scene (+90 degrees, counter-clockwise as core/sim turns it), for any N.
  TempDir dir;
  const LensCenter centre{299.5, 299.5};
  const CatalogueColumns a = random_columns(2000, 11);
  const std::vector<std::string> cats = {write_columns(dir, "rot0.fits", a),
                                         write_columns(dir, "rot1.fits", scene_twin(a, centre.x, centre.y))};
  const SourceColumns first = SourceColumns::from_table(io::read_fits_table(cats[0]), cats[0]);
  for (int sectors : {16, 6}) {
    SCOPED_TRACE(sectors);
    ProfileRequest q = request(cats);
    q.sectors = sectors;
    q.twins = "scene";
    const ProfileRun run = run_profile(q);
    EXPECT_EQ(run.request.group_size, 2);
    EXPECT_EQ(run.names[1], "rot0.fits+#sector1");
    const auto first_sectors = catalogue_sector_sums(first, centre, run.bins, sectors);
    EXPECT_TRUE(units_hold_galaxies_with_their_twins(run.parts, first_sectors));
    // The sectors turned the other way, or not at all (a pair per unit, today's --group-size 2),
    // split galaxies from their twins: the check above can fail.
    ProfileRequest unturned = request(cats);
    unturned.sectors = sectors;
    unturned.group_size = 2;
    EXPECT_FALSE(units_hold_galaxies_with_their_twins(run_profile(unturned).parts, first_sectors));
    const SourceColumns second = SourceColumns::from_table(io::read_fits_table(cats[1]), cats[1]);
    std::vector<ProfileSums> wrong_sense = catalogue_sector_sums(first, centre, run.bins, sectors);
    const auto turned_back = catalogue_sector_sums(second, centre, run.bins, sectors, {}, false, -1);
    for (std::size_t k = 0; k < wrong_sense.size(); ++k) wrong_sense[k] += turned_back[k];
    EXPECT_FALSE(units_hold_galaxies_with_their_twins(wrong_sense, first_sectors));
  }
  // With the twins together the jackknife sees 16 units of two copies, not 32 independent ones.
  ProfileRequest q = request(cats);
  q.sectors = 16;
  q.twins = "scene";
  EXPECT_EQ(run_profile(q).parts.size(), 16u);
}

TEST(ProfileRun, SceneTwinsOfTheSimulatorShareAResamplingUnit) {
  // The same through core/sim itself: rotation 0 and its scene twin (rotation 1) of one small NFW
  // field, catalogued at their truth image positions with their lensed shapes, so a change of the
  // simulator's rotation sense or pixel frame shows here.
  static const lensing::NfwHalo halo(1e15, 3.95, 0.25, 1.0);
  const sim::SourceLensingModel model = sim::SourceLensingModel::nfw(halo.lens(), sim::LensMode::kNfwExact, {});
  const render::Renderer renderer(std::make_shared<psf::Moffat>(psf::Moffat::from_fwhm(2.5, 0.8)));
  sim::FieldOptions o;
  o.nx = o.ny = 400;
  o.seed = 5;
  o.threads = 2;
  const sim::FieldResult r0 = simulate_field(o, model, renderer);
  o.rotation = 1;
  const sim::FieldResult r1 = simulate_field(o, model, renderer);
  ASSERT_EQ(r0.truth.size(), r1.truth.size());
  CatalogueColumns c0, c1;
  for (std::size_t i = 0; i < r0.truth.size(); ++i) {
    if (r0.truth[i].flag != 0 || r1.truth[i].flag != 0) continue;
    for (auto [t, c] : {std::pair{&r0.truth[i], &c0}, std::pair{&r1.truth[i], &c1}}) {
      c->x.push_back(t->x), c->y.push_back(t->y);
      c->e1.push_back(t->profile.e1_disk + t->lensing.g1), c->e2.push_back(t->profile.e2_disk + t->lensing.g2);
      c->de1.push_back(1), c->de2.push_back(1), c->w.push_back(1), c->dw1.push_back(0), c->dw2.push_back(0);
    }
  }
  ASSERT_GT(c0.x.size(), 200u);
  TempDir dir;
  const std::vector<std::string> cats = {write_columns(dir, "rot0.fits", c0), write_columns(dir, "rot1.fits", c1)};
  ProfileRequest q = request(cats);
  q.center = LensCenter{199.5, 199.5};  // the halo: the patch centre
  q.bins = "linear:5:40:3";
  q.sectors = 8;
  q.twins = "scene";
  const ProfileRun run = run_profile(q);
  const SourceColumns first = SourceColumns::from_table(io::read_fits_table(cats[0]), cats[0]);
  EXPECT_TRUE(units_hold_galaxies_with_their_twins(run.parts, catalogue_sector_sums(first, *q.center, run.bins, 8)));
}

TEST(ProfileRun, TwinsSettingsAreChecked) {
  ProfileRequest q = request({"/nonexistent/a.fits", "/nonexistent/b.fits"});
  q.twins = "rotated";
  EXPECT_NE(error_of([&] { prepare_profile(q); }).find("--twins 'rotated': expected none, scene or shape"),
            std::string::npos);
  q.twins = "scene";
  q.group_size = 3;
  EXPECT_NE(error_of([&] { prepare_profile(q); }).find("--group-size 3 must be even"), std::string::npos);
  q = request({"/nonexistent/a.fits", "/nonexistent/b.fits", "/nonexistent/c.fits"});
  q.twins = "shape";
  EXPECT_NE(error_of([&] { prepare_profile(q); }).find("in pairs (rotation 0, rotation 1): got 3"), std::string::npos);
  q = request({"/nonexistent/a.fits", "/nonexistent/b.fits", "/nonexistent/c.fits", "/nonexistent/d.fits"});
  q.twins = "shape";
  q.sectors = 4;
  EXPECT_EQ(prepare_profile(q).units(), 8u);  // 2 pairs x 4 sectors
  q.group_size = 4;
  EXPECT_EQ(prepare_profile(q).units(), 4u);
}

TEST(ProfileRun, ShapeTwinsShareAUnitWithoutTurnedSectors) {
  // Shape twins sit at the same positions (shapes turned in place): each pair is one unit and
  // sector k of both members is summed, so the pair's intrinsic e_T cancel inside every unit.
  TempDir dir;
  CatalogueColumns a = random_columns(1000, 12), b = a;
  for (std::size_t i = 0; i < b.x.size(); ++i) b.e1[i] = -b.e1[i], b.e2[i] = -b.e2[i];
  const std::vector<std::string> cats = {write_columns(dir, "s0.fits", a), write_columns(dir, "s1.fits", b)};
  ProfileRequest q = request(cats);
  q.sectors = 8;
  q.twins = "shape";
  const ProfileRun run = run_profile(q);
  ASSERT_EQ(run.parts.size(), 8u);
  const SourceColumns first = SourceColumns::from_table(io::read_fits_table(cats[0]), cats[0]);
  const auto first_sectors = catalogue_sector_sums(first, *q.center, run.bins, 8);
  for (std::size_t k = 0; k < 8; ++k)
    for (std::size_t b = 0; b < run.parts[k].size(); ++b) {
      EXPECT_EQ(run.parts[k].bin(b).count, 2 * first_sectors[k].bin(b).count) << k << " " << b;
      EXPECT_NEAR(run.parts[k].bin(b).e_t.value(), 0, 1e-12) << k << " " << b;
    }
}

}  // namespace
}  // namespace anacal::analysis
