#include "anacal/psf/grid_psf.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "anacal/core/error.h"
#include "anacal/core/input_file.h"
#include "anacal/core/number_text.h"
#include "anacal/core/sha256.h"
#include "anacal/io/fits_cube.h"
#include "anacal/psf/psf_image.h"

namespace anacal::psf {
namespace {

[[noreturn]] void invalid(const std::string& message) { core::fail(core::ErrorCode::kInvalidArgument, message); }

// x_edges[k] <= v < x_edges[k + 1], clamped to [0, n - 1].
int find_cell(const std::vector<double>& edges, double v) {
  const auto it = std::upper_bound(edges.begin(), edges.end(), v);  // first edge > v
  const auto k = static_cast<int>(it - edges.begin()) - 1;
  return std::clamp(k, 0, static_cast<int>(edges.size()) - 2);
}

void validate_edges(const std::vector<double>& edges, int n, const std::string& name) {
  if (static_cast<int>(edges.size()) != n + 1)
    invalid(name + " must have n_cells + 1 = " + std::to_string(n + 1) + " values, got " + std::to_string(edges.size()));
  for (std::size_t k = 0; k < edges.size(); ++k) {
    if (!std::isfinite(edges[k])) invalid(name + "[" + std::to_string(k) + "] is not finite");
    if (k > 0 && !(edges[k] > edges[k - 1]))
      invalid(name + " must be strictly increasing, but " + name + "[" + std::to_string(k) + "] = " +
              core::format_shortest(edges[k]) + " <= " + name + "[" + std::to_string(k - 1) + "] = " +
              core::format_shortest(edges[k - 1]));
  }
}

std::string read_text(const std::string& path, const std::string& what) {
  constexpr std::int64_t kMaxLayoutBytes = 16 << 20;  // a layout is a few kB; refuse anything huge
  core::InputFile file(path, what);
  if (file.size() > kMaxLayoutBytes)
    invalid(what + " " + path + " is " + std::to_string(file.size()) + " bytes, more than the " +
            std::to_string(kMaxLayoutBytes) + " a cell layout may have");
  return file.read_rest();
}

template <typename T>
T field(const nlohmann::json& j, const char* key, const std::string& where) {
  if (!j.contains(key)) invalid(where + ": no \"" + key + "\" field");
  try {
    return j.at(key).get<T>();
  } catch (const nlohmann::json::exception&) {
    invalid(where + ": \"" + key + "\" has the wrong type (" + j.at(key).type_name() + ")");
  }
}

}  // namespace

int GridLayout::cell_at(double x, double y) const {
  return find_cell(y_edges, y) * n_cells_x + find_cell(x_edges, x);
}

void validate(const GridLayout& g) {
  if (g.n_cells_x < 1 || g.n_cells_y < 1)
    invalid("n_cells_x and n_cells_y must be >= 1, got " + std::to_string(g.n_cells_x) + " and " +
            std::to_string(g.n_cells_y));
  if (g.n_cells_x > 4096 || g.n_cells_y > 4096 || g.num_cells() > 65536)
    invalid("a PSF grid may have at most 65536 cells, got " + std::to_string(g.n_cells_x) + "x" +
            std::to_string(g.n_cells_y));
  validate_edges(g.x_edges, g.n_cells_x, "x_edges");
  validate_edges(g.y_edges, g.n_cells_y, "y_edges");
}

GridPsf::GridPsf(GridLayout layout, std::vector<core::ImageD> planes, std::string source)
    : layout_(std::move(layout)), planes_(std::move(planes)), source_(std::move(source)) {
  validate(layout_);
  if (static_cast<int>(planes_.size()) != layout_.num_cells())
    invalid("the PSF grid has " + std::to_string(layout_.num_cells()) + " cells (" + std::to_string(layout_.n_cells_x) +
            "x" + std::to_string(layout_.n_cells_y) + ") but " + std::to_string(planes_.size()) + " PSF planes");
  for (std::size_t c = 0; c < planes_.size(); ++c) {
    const core::ImageD& p = planes_[c];
    const std::string name = "PSF plane " + std::to_string(c);
    if (p.nx() != planes_.front().nx() || p.ny() != planes_.front().ny())
      invalid(name + " is " + std::to_string(p.nx()) + "x" + std::to_string(p.ny()) + ", unlike plane 0");
    if (p.nx() == 0 || p.nx() != p.ny() || p.nx() % 2 != 0)
      invalid(name + " must be square with an even side, got " + std::to_string(p.nx()) + "x" + std::to_string(p.ny()));
    double sum = 0;
    std::size_t bad = 0;
    for (double v : p.values()) {
      bad += !std::isfinite(v);
      sum += v;
    }
    if (bad) invalid(name + " has " + std::to_string(bad) + " non-finite pixels");
    if (!(sum > 0)) invalid(name + " must have a positive sum, got " + core::format_significant(sum, 10));
  }
}

std::string GridPsf::describe() const {
  std::string s = "grid " + std::to_string(layout_.n_cells_x) + "x" + std::to_string(layout_.n_cells_y);
  if (!source_.empty()) s += " (" + source_ + ")";
  return s;
}

namespace {

nlohmann::json parse_layout(const std::string& layout_path, const std::string& text) {
  const std::string where = "PSF grid " + layout_path;
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    invalid(where + ": not valid JSON (" + e.what() + ")");
  }
  if (!j.is_object()) invalid(where + ": must be a JSON object");
  return j;
}

std::string resolve_cube(const std::string& layout_path, const nlohmann::json& j) {
  const auto cube_name = field<std::string>(j, "psf_file", "PSF grid " + layout_path);
  if (cube_name.empty()) invalid("PSF grid " + layout_path + ": \"psf_file\" is empty");
  const std::filesystem::path cube_rel(cube_name);
  return cube_rel.is_absolute() ? cube_name : (std::filesystem::path(layout_path).parent_path() / cube_rel).string();
}

}  // namespace

std::string grid_psf_cube_path(const std::string& layout_path) {
  return resolve_cube(layout_path, parse_layout(layout_path, read_text(layout_path, "PSF grid")));
}

GridLayoutFile read_grid_layout(const std::string& layout_path) {
  const std::string where = "PSF grid " + layout_path;
  const std::string text = read_text(layout_path, "PSF grid");
  const nlohmann::json j = parse_layout(layout_path, text);
  GridLayoutFile f;
  f.layout_path = layout_path;
  f.layout.n_cells_x = field<int>(j, "n_cells_x", where);
  f.layout.n_cells_y = field<int>(j, "n_cells_y", where);
  f.layout.x_edges = field<std::vector<double>>(j, "x_edges", where);
  f.layout.y_edges = field<std::vector<double>>(j, "y_edges", where);
  f.cube_path = resolve_cube(layout_path, j);
  try {
    validate(f.layout);
  } catch (const core::Error& e) {
    invalid(where + ": " + e.what());
  }
  f.layout_sha256 = core::sha256_hex(text);
  return f;
}

GridPsfFile load_grid_psf(GridLayout layout, const std::string& cube_path, int npix, const GridLayoutOrigin& origin,
                          const std::string& cube_sha256) {
  const std::string where = "PSF grid " + origin.name;
  try {
    validate(layout);
  } catch (const core::Error& e) {
    invalid(where + ": " + e.what());
  }
  core::InputFile cube_file(cube_path, "PSF grid cube");  // a regular file before CFITSIO opens it
  const std::string cube_sha = cube_sha256.empty() ? core::sha256_hex(cube_file) : cube_sha256;
  io::FitsCube cube = io::read_image_cube(cube_path);
  if (static_cast<int>(cube.planes.size()) != layout.num_cells())
    invalid(where + ": the layout has " + std::to_string(layout.num_cells()) + " cells (" +
            std::to_string(layout.n_cells_x) + "x" + std::to_string(layout.n_cells_y) + ") but " + cube_path + " has " +
            std::to_string(cube.planes.size()) + " planes (NAXIS3)");
  const core::ImageD& first = cube.planes.front();
  if (npix > 0 && (first.nx() != npix || first.ny() != npix))
    invalid(cube_path + ": PSF planes are " + std::to_string(first.nx()) + "x" + std::to_string(first.ny()) +
            " but the stamp is npix x npix = " + std::to_string(npix) + "x" + std::to_string(npix) +
            " (grid planes are used as stored, not cropped or padded)");
  std::vector<double> sums;
  for (const core::ImageD& p : cube.planes) {
    double s = 0;
    for (double v : p.values()) s += v;
    sums.push_back(s);
  }
  try {
    GridPsf(layout, cube.planes);  // validates every plane before it is normalised
  } catch (const core::Error& e) {
    invalid(cube_path + ": " + e.what());
  }
  // Normalised exactly as --psf is (prepare_psf_image: divided by the sum), so a grid whose every
  // plane is the --psf image measures bit for bit as --psf alone.
  for (core::ImageD& p : cube.planes) p = prepare_psf_image(p, static_cast<int>(p.nx())).image;
  GridPsf model(std::move(layout), std::move(cube.planes), std::filesystem::path(origin.name).filename().string());
  return GridPsfFile{std::move(model), origin.name, cube_path, origin.sha256, cube_sha, std::move(sums)};
}

GridPsfFile read_grid_psf(const std::string& layout_path, int npix) {
  GridLayoutFile f = read_grid_layout(layout_path);
  return load_grid_psf(std::move(f.layout), f.cube_path, npix, {layout_path, f.layout_sha256});
}

}  // namespace anacal::psf
