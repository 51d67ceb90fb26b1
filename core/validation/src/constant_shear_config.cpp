// Options of the constant-shear test: checks, the fingerprint of stored results, the entry list.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "anacal/config/config_builder.h"
#include "anacal/core/error.h"
#include "anacal/core/sha256.h"
#include "anacal/validation/constant_shear.h"

namespace anacal::validation {
namespace {

using core::ErrorCode;

[[noreturn]] void invalid(const std::string& message) { core::fail(ErrorCode::kInvalidArgument, "constant shear: " + message); }

std::string exact(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

void check_list(const std::vector<double>& values, const char* name, double lo, bool lo_open, double hi) {
  if (values.empty()) invalid(std::string(name) + " list is empty");
  for (std::size_t i = 0; i < values.size(); ++i) {
    const double v = values[i];
    if (!std::isfinite(v) || (lo_open ? !(v > lo) : !(v >= lo)) || !(v < hi))
      invalid(std::string(name) + " = " + exact(v) + " is outside " + (lo_open ? "(" : "[") + exact(lo) + ", " + exact(hi) + ")");
    for (std::size_t j = 0; j < i; ++j)
      if (values[j] == v) invalid(std::string(name) + " = " + exact(v) + " is listed twice");
  }
}

}  // namespace

std::string_view to_string(Population p) { return p == Population::kIsolated ? "isolated" : "blended"; }

Population population_from_string(std::string_view name) {
  if (name == "isolated") return Population::kIsolated;
  if (name == "blended") return Population::kBlended;
  invalid("unknown population '" + std::string(name) + "' (isolated or blended)");
}

std::string_view to_string(BlendedPositions p) { return p == BlendedPositions::kSheared ? "sheared" : "fixed"; }

BlendedPositions blended_positions_from_string(std::string_view name) {
  if (name == "sheared") return BlendedPositions::kSheared;
  if (name == "fixed") return BlendedPositions::kFixed;
  invalid("unknown blended positions '" + std::string(name) + "' (sheared or fixed)");
}

void validate(const ConstantShearConfig& c) {
  check_list(c.gammas, "gamma", 0.0, true, 0.5);
  check_list(c.kappas, "kappa", 0.0, false, 0.5);
  if (c.populations.empty()) invalid("population list is empty");
  for (std::size_t i = 0; i < c.populations.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (c.populations[i] == c.populations[j]) invalid("population " + std::string(to_string(c.populations[i])) + " is listed twice");
  if (c.groups < 1) invalid("groups must be >= 1, got " + std::to_string(c.groups));
  if (!(c.pixel_scale > 0) || !std::isfinite(c.pixel_scale)) invalid("pixel scale must be > 0");
  if (!(c.psf_fwhm > 0) || !(c.psf_beta > 1)) invalid("the Moffat PSF needs fwhm > 0 and beta > 1");
  if (!(c.noise_sigma >= 0) || !std::isfinite(c.noise_sigma)) invalid("noise sigma must be finite and >= 0");
  if (!(c.noiseless_threshold_variance > 0)) invalid("the noiseless threshold variance must be > 0");
  if (c.isolated_cells < 2 || c.isolated_cells % 2 != 0)
    invalid("isolated cells per side must be even and >= 2 (4 rotations per galaxy), got " + std::to_string(c.isolated_cells));
  if (c.cell_pixels < c.fpfs.npix)
    invalid("cells of " + std::to_string(c.cell_pixels) + " px would overlap the " + std::to_string(c.fpfs.npix) +
            "-px measurement stamps");
  if (!(c.isolated_mag_min >= 20.0) || !(c.isolated_mag_max > c.isolated_mag_min) || !(c.isolated_mag_max <= 28.5))
    invalid("the isolated magnitude range must lie in [20, 28.5) with min < max (the population's histogram)");
  if (c.isolated_anacal_grid && !(c.isolated_mag_min < 25)) invalid("AnaCal's grid galaxies need a magnitude floor < 25");
  if (!(c.isolated_hlr_min > 0 && c.isolated_hlr_min < 3)) invalid("the isolated hlr floor must be in (0, 3) arcsec");
  if (c.margin_pixels < c.fpfs.bound + 1) invalid("the blended margin must exceed the detection bound (" + std::to_string(c.fpfs.bound) + " px)");
  if (c.blended_size < std::max(c.fpfs.npix, 2 * c.margin_pixels + 64))
    invalid("blended images must be at least " + std::to_string(std::max(c.fpfs.npix, 2 * c.margin_pixels + 64)) + " px");
  if (!(c.blended_density > 0) || !std::isfinite(c.blended_density)) invalid("blended density must be > 0");
  if (c.blended_positions != BlendedPositions::kSheared && c.blended_positions != BlendedPositions::kFixed)
    invalid("blended positions must be sheared or fixed");
  if (!(c.threshold_noise_sigma >= 0) || !std::isfinite(c.threshold_noise_sigma))
    invalid("the threshold noise sigma must be finite and >= 0 (0 = the image noise)");
  if (c.isolated_cells > 4096 || c.blended_size > 20000) invalid("group images are limited to 20000 px on a side");
  config::Settings s;
  s.fpfs = c.fpfs;
  config::validate(s);
}

std::string fingerprint(const ConstantShearConfig& c) {
  config::Settings s;
  s.fpfs = c.fpfs;
  std::string text = "anacal constant-shear group v1\n";
  text += "seed " + std::to_string(c.seed) + "\n";
  text += "pixel_scale " + exact(c.pixel_scale) + "\npsf moffat " + exact(c.psf_fwhm) + " " + exact(c.psf_beta) + "\n";
  text += "noise " + exact(c.noise_sigma) + " renoise " + std::to_string(c.renoise) + " threshold_variance " +
          exact(c.noiseless_threshold_variance) + "\n";
  text += "isolated " + std::to_string(c.isolated_cells) + " " + std::to_string(c.cell_pixels) + " " + exact(c.isolated_mag_min) + " " + exact(c.isolated_mag_max) + " " + exact(c.isolated_hlr_min) + " " + std::to_string(c.isolated_anacal_grid) + "\n";
  text += "blended " + std::to_string(c.blended_size) + " " + exact(c.blended_density) + " " + std::to_string(c.margin_pixels) + "\n";
  text += config::dump_yaml(s, false);
  // Later options, written only when not at their default (stored results keep their fingerprint).
  if (c.blended_positions != BlendedPositions::kSheared) text += "blended_positions " + std::string(to_string(c.blended_positions)) + "\n";
  if (c.unit_weight) text += "unit_weight 1\n";
  if (c.threshold_noise_sigma > 0) text += "threshold_noise_sigma " + exact(c.threshold_noise_sigma) + "\n";
  if (c.render_fft != render::FftRule::kGalSim) text += "render_fft " + std::string(render::fft_rule_name(c.render_fft)) + "\n";
  if (c.noise_generator != sim::NoiseGenerator::kPolar)
    text += "noise_generator " + std::string(sim::noise_generator_name(c.noise_generator)) + "\n";
  return core::sha256_hex(text);
}

std::vector<EntryKey> entries_of(const ConstantShearConfig& c) {
  std::vector<EntryKey> out;
  for (Population p : c.populations)
    for (double k : c.kappas)
      for (double g : c.gammas) out.push_back({p, g, k});
  return out;
}

const EntrySums* GroupResult::find(const EntryKey& key) const {
  for (const EntrySums& e : entries)
    if (e.key == key) return &e;
  return nullptr;
}

}  // namespace anacal::validation
