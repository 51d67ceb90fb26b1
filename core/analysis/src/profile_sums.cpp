#include "anacal/analysis/profile_sums.h"

#include <array>
#include <cmath>
#include <numbers>
#include <string>

#include "anacal/core/error.h"

namespace anacal::analysis {

BinSums& BinSums::operator+=(const BinSums& o) {
  count += o.count;
  w += o.w, e_t += o.e_t, e_x += o.e_x, r_t += o.r_t, r_x += o.r_x;
  e_t2 += o.e_t2, e_x2 += o.e_x2, theta += o.theta, r_t_theta += o.r_t_theta;
  return *this;
}

BinSums& BinSums::operator-=(const BinSums& o) {
  count -= o.count;
  w -= o.w, e_t -= o.e_t, e_x -= o.e_x, r_t -= o.r_t, r_x -= o.r_x;
  e_t2 -= o.e_t2, e_x2 -= o.e_x2, theta -= o.theta, r_t_theta -= o.r_t_theta;
  return *this;
}

ProfileSums::ProfileSums(const RadialBins& bins, const ModelGridOptions& grid)
    : grid_(std::make_shared<const ModelGrid>(bins, grid)), bins_(bins.size()), model_(grid_->num_nodes()) {}

void ProfileSums::add(const TangentialSource& s) {
  const int b = grid_->bins().find(s.theta);
  if (b < 0) {
    ++outside_;
    return;
  }
  BinSums& t = bins_[b];
  ++t.count;
  t.w.add(s.w);
  t.e_t.add(s.e_t);
  t.e_x.add(s.e_x);
  t.r_t.add(s.r_t);
  t.r_x.add(s.r_x);
  t.e_t2.add(s.e_t * s.e_t);
  t.e_x2.add(s.e_x * s.e_x);
  t.theta.add(s.theta);
  t.r_t_theta.add(s.r_t * s.theta);
  std::array<double, 32> l;
  const std::size_t first = grid_->lagrange(static_cast<std::size_t>(b), s.theta, l.data());
  for (int k = 0; k < grid_->options().nodes_per_subbin; ++k) model_[first + k].add(s.r_t * l[k]);
}

void ProfileSums::add(std::span<const TangentialSource> sources) {
  for (const auto& s : sources) add(s);
}

void ProfileSums::check_compatible(const ProfileSums& o) const {
  if (grid_ == o.grid_) return;
  if (!(grid_->bins() == o.grid_->bins()) || !(grid_->options() == o.grid_->options()))
    core::fail(core::ErrorCode::kInvalidArgument, "profile sums: cannot combine sums with different bins or model grids");
}

ProfileSums& ProfileSums::operator+=(const ProfileSums& o) {
  check_compatible(o);
  for (std::size_t b = 0; b < bins_.size(); ++b) bins_[b] += o.bins_[b];
  for (std::size_t k = 0; k < model_.size(); ++k) model_[k] += o.model_[k];
  outside_ += o.outside_;
  return *this;
}

ProfileSums& ProfileSums::operator-=(const ProfileSums& o) {
  check_compatible(o);
  for (std::size_t b = 0; b < bins_.size(); ++b) bins_[b] -= o.bins_[b];
  for (std::size_t k = 0; k < model_.size(); ++k) model_[k] -= o.model_[k];
  outside_ -= o.outside_;
  return *this;
}

bool operator==(const ProfileSums& a, const ProfileSums& b) {
  return a.grid_->bins() == b.grid_->bins() && a.grid_->options() == b.grid_->options() && a.bins_ == b.bins_ &&
         a.model_ == b.model_ && a.outside_ == b.outside_;
}

ProfileSums catalogue_sums(const SourceColumns& sources, LensCenter center, const RadialBins& bins,
                           const ModelGridOptions& grid, bool allow_outside_center) {
  check_center(sources, center, allow_outside_center);
  ProfileSums sums(bins, grid);
  sums.add(tangential_sources(sources, center));
  return sums;
}

std::vector<ProfileSums> catalogue_sector_sums(const SourceColumns& sources, LensCenter center, const RadialBins& bins,
                                               int sectors, const ModelGridOptions& grid, bool allow_outside_center,
                                               int sector_quarter_turns) {
  if (sectors < 1 || sectors > 100000)
    core::fail(core::ErrorCode::kInvalidArgument, "profile: sectors must be in [1, 100000] (got " + std::to_string(sectors) + ")");
  check_center(sources, center, allow_outside_center);
  const ProfileSums empty(bins, grid);
  std::vector<ProfileSums> out(static_cast<std::size_t>(sectors), empty);  // all share one grid
  const std::vector<TangentialSource> t = tangential_sources(sources, center);
  const int turns_back = ((sector_quarter_turns % 4) + 4) % 4;
  for (std::size_t i = 0; i < t.size(); ++i) {
    double dx = sources.x[i] - center.x, dy = sources.y[i] - center.y;
    for (int q = 0; q < turns_back; ++q) {  // -90° each: (dx, dy) -> (dy, -dx)
      const double turned = dx;
      dx = dy;
      dy = -turned;
    }
    double phi = std::atan2(dy, dx);
    if (phi < 0) phi += 2 * std::numbers::pi;
    auto k = static_cast<std::size_t>(phi / (2 * std::numbers::pi) * sectors);
    if (k >= out.size()) k = out.size() - 1;  // φ rounding up to 2π
    out[k].add(t[i]);
  }
  return out;
}

}  // namespace anacal::analysis
