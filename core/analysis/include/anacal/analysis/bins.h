#pragma once
// Radial bins about a lens centre (docs/design/lensing.md §3): edges in arcsec, the paper's 15 linear bins from
// 15″ to 495″ by default, linear, logarithmic or explicit edges, given in arcsec or physical Mpc
// (converted at z_lens).
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "anacal/cosmology/constants.h"
#include "anacal/cosmology/cosmology.h"

namespace anacal::analysis {

enum class BinUnit { kArcsec, kMpc };

// "linear:LO:HI:N", "log:LO:HI:N" (N bins, equal width in θ or ln θ) or "edges:A,B,C,..."
// (strictly increasing, >= 0; log needs LO > 0). kInvalidArgument naming the spec otherwise.
struct BinSpec {
  std::string text;  // as given, for headers
  std::vector<double> edges;  // in the spec's unit
  static BinSpec parse(std::string_view spec);
};

class RadialBins {
 public:
  // kInvalidArgument unless >= 2 finite, strictly increasing edges >= 0 (arcsec).
  explicit RadialBins(std::vector<double> edges_arcsec);
  static RadialBins paper_default();  // linear:15:495:15
  // Mpc edges need z_lens (kInvalidArgument otherwise) and become arcsec through D_A(z_lens).
  static RadialBins from_spec(const BinSpec& spec, BinUnit unit, std::optional<double> z_lens = std::nullopt,
                              const cosmology::Cosmology& cosmology = cosmology::Cosmology::planck18(),
                              cosmology::ConstantSet constants = cosmology::ConstantSet::kLenstronomy);

  std::size_t size() const { return edges_.size() - 1; }
  const std::vector<double>& edges() const { return edges_; }
  double lo(std::size_t b) const { return edges_[b]; }
  double hi(std::size_t b) const { return edges_[b + 1]; }
  // The bin with lo <= θ < hi, or -1 outside all bins.
  int find(double theta) const;
  friend bool operator==(const RadialBins&, const RadialBins&) = default;

 private:
  std::vector<double> edges_;
};

BinUnit parse_bin_unit(std::string_view unit);  // "arcsec" or "mpc"

}  // namespace anacal::analysis
