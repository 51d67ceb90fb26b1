#pragma once
// A piecewise-constant PSF on a grid of cells (the varying_psf reference set's psf_object): a
// source at pixel (x, y) uses cell ix with x_edges[ix] <= x < x_edges[ix + 1] (likewise iy),
// clamped to the first / last cell outside the outer edges; plane c = iy * n_cells_x + ix of a
// FITS cube (numpy cube[c, y, x]). No interpolation between cells.
//
// The layout is a JSON file naming its cube relative to itself (docs/cli.md "PSF grid"):
//   {"psf_file": "psf_grid.fits", "n_cells_x": 3, "n_cells_y": 3,
//    "x_edges": [-0.5, 340.5, 682.5, 1023.5], "y_edges": [...]}    (other keys are ignored)
#include <cstdint>
#include <string>
#include <vector>

#include "anacal/psf/psf_model.h"

namespace anacal::psf {

struct GridLayout {
  int n_cells_x = 0, n_cells_y = 0;
  std::vector<double> x_edges, y_edges;  // n_cells + 1 each, strictly increasing, finite
  int num_cells() const { return n_cells_x * n_cells_y; }
  // The cell containing (x, y), clamped: iy * n_cells_x + ix.
  int cell_at(double x, double y) const;
};

// kInvalidArgument naming the field: counts < 1, edges not n + 1 finite increasing values.
void validate(const GridLayout& layout);

class GridPsf final : public PsfModel {
 public:
  // planes.size() must be layout.num_cells(); each plane square, even, finite, with sum > 0
  // (kInvalidArgument naming the plane).
  GridPsf(GridLayout layout, std::vector<core::ImageD> planes, std::string source = {});

  int npix() const override { return static_cast<int>(planes_.front().nx()); }
  std::int64_t cell(std::int64_t x, std::int64_t y) const override {
    return layout_.cell_at(static_cast<double>(x), static_cast<double>(y));
  }
  core::ImageD at(std::int64_t x, std::int64_t y) const override { return planes_[cell(x, y)]; }
  std::string describe() const override;

  const GridLayout& layout() const { return layout_; }
  const std::vector<core::ImageD>& planes() const { return planes_; }

 private:
  GridLayout layout_;
  std::vector<core::ImageD> planes_;
  std::string source_;
};

struct GridPsfFile {
  GridPsf model;
  std::string layout_path, cube_path;   // the layout file (or its origin's name), the cube read
  std::string layout_sha256, cube_sha256;  // layout_sha256 empty when the origin gave none
  std::vector<double> plane_sums;        // as stored; the model's planes are divided by them
};

// A layout JSON read and validated, its cube not yet opened (anacal-cli's remote measure reads this
// much locally and sends the layout typed; read_grid_psf() goes on to the cube).
struct GridLayoutFile {
  GridLayout layout;
  std::string layout_path, cube_path;  // the cube resolved relative to the layout's folder
  std::string layout_sha256;           // of the JSON file's bytes
};

// The JSON must parse and hold psf_file, n_cells_x, n_cells_y, x_edges, y_edges of the right
// types, and the layout must validate(); kInvalidArgument "PSF grid LAYOUT: ..." otherwise.
GridLayoutFile read_grid_layout(const std::string& layout_path);

// Where a layout came from, for messages and provenance (the JSON file, or anacald's typed
// anacal.v1 PsfGrid with the client's file name and digest when it sent them).
struct GridLayoutOrigin {
  std::string name;     // "PSF grid NAME: ..." in messages; the file name in describe()
  std::string sha256;   // of the layout file, empty when unknown
};

// The model from a validated layout and its cube (the second half of read_grid_psf(): one set of
// checks and messages for both callers). `cube_sha256` empty = computed from the file.
GridPsfFile load_grid_psf(GridLayout layout, const std::string& cube_path, int npix, const GridLayoutOrigin& origin,
                          const std::string& cube_sha256 = {});

// Reads and validates the layout JSON and its cube (read_grid_layout, then load_grid_psf): the JSON must parse and hold psf_file,
// n_cells_x, n_cells_y, x_edges, y_edges of the right types; the cube must be a 3-D FITS image with
// n_cells_x * n_cells_y planes of `npix` x `npix` (when npix > 0), finite with a positive sum;
// each plane is then normalised to unit sum as prepare_psf_image does for --psf. Every refusal is
// kInvalidArgument (kNotFound for a missing file) naming the file and the problem.
GridPsfFile read_grid_psf(const std::string& layout_path, int npix);

// The cube a layout names, resolved as read_grid_psf does (for output-is-not-an-input checks);
// the same refusals for the JSON itself.
std::string grid_psf_cube_path(const std::string& layout_path);

}  // namespace anacal::psf
