#pragma once
// Per-bin sufficient statistics of a tangential-shear profile. Every sum is an ExactSum, so
// ProfileSums of disjoint parts (catalogue halves, 90° pairs, realisations) add to the sums of the
// whole bit for bit, and a part subtracts exactly (delete-one jackknife).
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "anacal/analysis/bins.h"
#include "anacal/analysis/exact_sum.h"
#include "anacal/analysis/model_grid.h"
#include "anacal/analysis/tangential.h"

namespace anacal::analysis {

struct BinSums {
  std::int64_t count = 0;
  ExactSum w;
  ExactSum e_t, e_x;    // Σ of the rotated w e
  ExactSum r_t, r_x;    // Σ R_T, Σ R_X
  ExactSum e_t2, e_x2;  // Σ e_T², Σ e_X² (shape-noise errors)
  ExactSum theta;       // Σ θ
  ExactSum r_t_theta;   // Σ R_T θ
  BinSums& operator+=(const BinSums& o);
  BinSums& operator-=(const BinSums& o);
  friend bool operator==(const BinSums&, const BinSums&) = default;
};

class ProfileSums {
 public:
  explicit ProfileSums(const RadialBins& bins = RadialBins::paper_default(), const ModelGridOptions& grid = {});

  // Sources outside all bins are counted in outside() and otherwise ignored.
  void add(const TangentialSource& s);
  void add(std::span<const TangentialSource> sources);

  // kInvalidArgument unless both have the same bins and model grid.
  ProfileSums& operator+=(const ProfileSums& o);
  ProfileSums& operator-=(const ProfileSums& o);
  friend ProfileSums operator+(ProfileSums a, const ProfileSums& b) { return a += b; }
  friend ProfileSums operator-(ProfileSums a, const ProfileSums& b) { return a -= b; }
  friend bool operator==(const ProfileSums& a, const ProfileSums& b);

  const RadialBins& bins() const { return grid_->bins(); }
  const ModelGrid& grid() const { return *grid_; }
  std::size_t size() const { return bins_.size(); }
  const BinSums& bin(std::size_t b) const { return bins_[b]; }
  // Node k: Σ R_T ℓ_k(θ) over the sources of its sub-bin (ModelGrid).
  const std::vector<ExactSum>& model_weights() const { return model_; }
  std::int64_t outside() const { return outside_; }
  // Raw access for reading sums files (profile_io); not for accumulation.
  BinSums& mutable_bin(std::size_t b) { return bins_[b]; }
  std::vector<ExactSum>& mutable_model_weights() { return model_; }
  void set_outside(std::int64_t n) { outside_ = n; }

 private:
  void check_compatible(const ProfileSums& o) const;
  std::shared_ptr<const ModelGrid> grid_;
  std::vector<BinSums> bins_;
  std::vector<ExactSum> model_;
  std::int64_t outside_ = 0;
};

// Sums of one catalogue about a centre (check_center applied first).
ProfileSums catalogue_sums(const SourceColumns& sources, LensCenter center, const RadialBins& bins,
                           const ModelGridOptions& grid = {}, bool allow_outside_center = false);

// The same split into `sectors` azimuthal sectors about the centre (sector k holds
// 2πk/N <= φ < 2π(k + 1)/N, φ in [0, 2π) from +x): resampling units inside one catalogue that
// each cover every radius. They add up exactly to catalogue_sums. kInvalidArgument for
// sectors < 1.
// `sector_quarter_turns` q turns the sectors with the catalogue by q × 90° counter-clockwise
// (φ measured from +x turned by q quarter turns): the scene twin of a catalogue (core/sim
// rotation 1, turned by +90° about the halo) with q = 1 puts each galaxy's twin in the sector
// of the galaxy. The position is turned back exactly (swap and negate), so an exact twin lands
// in the same sector bit for bit, whatever N.
std::vector<ProfileSums> catalogue_sector_sums(const SourceColumns& sources, LensCenter center,
                                               const RadialBins& bins, int sectors,
                                               const ModelGridOptions& grid = {},
                                               bool allow_outside_center = false, int sector_quarter_turns = 0);

}  // namespace anacal::analysis
