// The PSF grid (psf/grid_psf.h): the nearest-cell rule of reference/fpfs/varying_psf/psf_grid.json,
// and every refusal of a bad layout or cube with a message naming the problem.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <string>

#include "anacal/core/error.h"
#include "anacal/psf/grid_psf.h"

namespace anacal::psf {
namespace {

std::string reference(const std::string& relative) { return std::string(ANACAL_REFERENCE_DIR) + "/fpfs/" + relative; }

GridLayout three_by_three() {
  GridLayout g;
  g.n_cells_x = g.n_cells_y = 3;
  g.x_edges = g.y_edges = {-0.5, 340.5, 682.5, 1023.5};
  return g;
}

TEST(GridLayout, NearestCellWithLowerEdgeInsideAndClampingOutside) {
  const GridLayout g = three_by_three();
  EXPECT_EQ(g.cell_at(0, 0), 0);
  EXPECT_EQ(g.cell_at(340, 0), 0);
  EXPECT_EQ(g.cell_at(341, 0), 1);
  EXPECT_EQ(g.cell_at(340.5, 0), 1);  // x_edges[ix] <= x: an edge belongs to the upper cell
  EXPECT_EQ(g.cell_at(1023, 0), 2);
  EXPECT_EQ(g.cell_at(0, 341), 3);   // c = iy * n_cells_x + ix
  EXPECT_EQ(g.cell_at(700, 400), 5);
  EXPECT_EQ(g.cell_at(-50, -50), 0);  // clamped
  EXPECT_EQ(g.cell_at(5000, 5000), 8);
  EXPECT_EQ(g.cell_at(1023.5, 0), 2);
}

void expect_invalid(const GridLayout& g, const std::string& words) {
  try {
    validate(g);
    FAIL() << "accepted a layout that should fail with '" << words << "'";
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
  }
}

TEST(GridLayout, RefusesBadEdgesAndCounts) {
  GridLayout g = three_by_three();
  g.x_edges = {-0.5, 340.5, 340.5, 1023.5};
  expect_invalid(g, "strictly increasing");
  g = three_by_three();
  g.y_edges = {-0.5, 1023.5};
  expect_invalid(g, "y_edges must have n_cells + 1 = 4");
  g = three_by_three();
  g.x_edges[2] = std::nan("");
  expect_invalid(g, "x_edges[2] is not finite");
  g = three_by_three();
  g.n_cells_x = 0;
  expect_invalid(g, "n_cells_x and n_cells_y must be >= 1");
}

TEST(GridPsfFile, ReadsTheReferenceGrid) {
  const GridPsfFile f = read_grid_psf(reference("varying_psf/psf_grid.json"), 64);
  EXPECT_EQ(f.model.layout().num_cells(), 9);
  EXPECT_EQ(f.model.npix(), 64);
  EXPECT_EQ(f.model.planes().size(), 9u);
  EXPECT_EQ(f.cube_sha256.size(), 64u);
  EXPECT_EQ(f.layout_sha256.size(), 64u);
  for (double s : f.plane_sums) EXPECT_NEAR(s, 1.0, 1e-12);
  // Cell 8 is the widest PSF (FWHM 0.95"): a lower peak than cell 0 (0.7").
  EXPECT_LT(f.model.at(1000, 1000)(32, 32), f.model.at(0, 0)(32, 32));
  EXPECT_EQ(f.model.cell(700, 400), 5);
  EXPECT_EQ(f.model.describe(), "grid 3x3 (psf_grid.json)");
}

// anacald's typed layout (anacal.v1 PsfGrid) goes through load_grid_psf, the second half of
// read_grid_psf: the same planes, cells and digests as the layout file; the same messages.
TEST(GridPsfFile, TypedLayoutGivesTheModelOfTheLayoutFile) {
  const GridPsfFile file = read_grid_psf(reference("varying_psf/psf_grid.json"), 64);
  const GridLayoutFile layout = read_grid_layout(reference("varying_psf/psf_grid.json"));
  EXPECT_EQ(layout.cube_path, file.cube_path);
  EXPECT_EQ(layout.layout_sha256, file.layout_sha256);
  const GridPsfFile typed = load_grid_psf(layout.layout, layout.cube_path, 64, {"client/psf_grid.json", "abc"});
  EXPECT_EQ(typed.model.describe(), "grid 3x3 (psf_grid.json)");
  EXPECT_EQ(typed.layout_sha256, "abc");
  EXPECT_EQ(typed.cube_sha256, file.cube_sha256);
  ASSERT_EQ(typed.model.planes().size(), file.model.planes().size());
  for (std::size_t c = 0; c < typed.model.planes().size(); ++c)
    EXPECT_EQ(typed.model.planes()[c].values(), file.model.planes()[c].values()) << c;
  EXPECT_EQ(typed.model.layout().x_edges, file.model.layout().x_edges);
  // A digest the caller verified is kept, not recomputed.
  EXPECT_EQ(load_grid_psf(layout.layout, layout.cube_path, 64, {"g", ""}, std::string(64, 'f')).cube_sha256,
            std::string(64, 'f'));
  GridLayout bad = layout.layout;
  std::swap(bad.x_edges[1], bad.x_edges[2]);
  try {
    load_grid_psf(bad, layout.cube_path, 64, {"client.json", ""});
    FAIL() << "accepted decreasing edges";
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("PSF grid client.json: x_edges must be strictly increasing"), std::string::npos)
        << e.what();
  }
}

class BadGridFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("grid_psf_test_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string write(const std::string& text) {
    const std::string path = (dir_ / "grid.json").string();
    std::ofstream(path) << text;
    return path;
  }
  void expect_refused(const std::string& json, const std::string& words, int npix = 64,
                      core::ErrorCode code = core::ErrorCode::kInvalidArgument) {
    const std::string path = write(json);
    try {
      read_grid_psf(path, npix);
      FAIL() << "accepted " << json;
    } catch (const core::Error& e) {
      EXPECT_EQ(e.code(), code) << e.what();
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  }
  std::string cube() const { return reference("varying_psf/psf_grid.fits"); }
  std::filesystem::path dir_;
};

TEST_F(BadGridFile, RefusedWithAMessageNamingTheProblem) {
  const std::string edges = R"("x_edges": [-0.5, 340.5, 682.5, 1023.5], "y_edges": [-0.5, 340.5, 682.5, 1023.5])";
  const std::string ok_cells = R"("n_cells_x": 3, "n_cells_y": 3, )";
  expect_refused("{ not json", "not valid JSON");
  expect_refused("[1, 2]", "must be a JSON object");
  expect_refused("{" + ok_cells + edges + "}", "no \"psf_file\" field");
  expect_refused(R"({"psf_file": ")" + cube() + R"(", "n_cells_x": "3", "n_cells_y": 3, )" + edges + "}",
                 "\"n_cells_x\" has the wrong type");
  expect_refused(R"({"psf_file": ")" + cube() + R"(", "n_cells_x": 3, "n_cells_y": 3, "x_edges": [0, 2, 1, 3], "y_edges": [-0.5, 340.5, 682.5, 1023.5]})",
                 "strictly increasing");
  expect_refused(R"({"psf_file": ")" + cube() + R"(", "n_cells_x": 2, "n_cells_y": 3, "x_edges": [-0.5, 500, 1023.5], "y_edges": [-0.5, 340.5, 682.5, 1023.5]})",
                 "has 9 planes (NAXIS3)");
  expect_refused(R"({"psf_file": ")" + cube() + R"(", )" + ok_cells + edges + "}", "npix x npix = 32x32", 32);
  expect_refused(R"({"psf_file": "missing.fits", )" + ok_cells + edges + "}", "missing.fits", 64, core::ErrorCode::kNotFound);
  // A 2-D image is not a cube.
  expect_refused(R"({"psf_file": ")" + reference("varying_psf/psf.fits") + R"(", )" + ok_cells + edges + "}",
                 "no 3-D image HDU", 64, core::ErrorCode::kFailedPrecondition);
}

TEST_F(BadGridFile, CubeIsFoundRelativeToTheLayout) {
  std::filesystem::copy_file(cube(), dir_ / "cube.fits");
  const std::string path = write(R"({"psf_file": "cube.fits", "n_cells_x": 3, "n_cells_y": 3,
    "x_edges": [-0.5, 340.5, 682.5, 1023.5], "y_edges": [-0.5, 340.5, 682.5, 1023.5]})");
  const GridPsfFile f = read_grid_psf(path, 64);
  EXPECT_EQ(f.cube_path, (dir_ / "cube.fits").string());
}

}  // namespace
}  // namespace anacal::psf
