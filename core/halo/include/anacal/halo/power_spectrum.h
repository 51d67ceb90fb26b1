#pragma once
// The linear matter power spectrum as colossus 1.3.6 computes it: Eisenstein & Hu 1998 transfer
// function (with baryon wiggles, colossus' default `eisenstein98`, or the zero-baryon fit),
// P(k) = norm · T² k^n_s at z = 0, normalised to σ8 with a top-hat window; with
// SigmaInterpolation::kColossusSpline the norm comes from colossus' own quad and colossus' P(k)
// spline table is kept for the σ nodes (sigma_table.h).
#include <vector>

#include "anacal/halo/cosmology_params.h"

namespace anacal::halo {

class LinearPowerSpectrum {
 public:
  // kInvalidArgument for non-physical parameters (validate()).
  explicit LinearPowerSpectrum(const HaloCosmologyParams& params);

  double transfer(double k_h_mpc) const;  // T(k), k in h/Mpc; kInvalidArgument for k <= 0
  double norm() const { return norm_; }   // P = norm · T² k^n_s at z = 0
  double n_s() const { return n_s_; }
  double sound_horizon_mpc_h() const { return sound_horizon_mpc_h_; }  // EH98 s

  // (1/2π²) ∫ T² k^{n_s} k³ W²(kR) d ln k without the norm, and optionally d/d ln R of it; with
  // colossus_pk, T² k^n_s comes from colossus' P(k) spline table (kColossusSpline only).
  double sigma2_unnormalised(double r_mpc_h, double* dsigma2_dlnr, bool colossus_pk = false) const;
  // T² k^n_s from colossus' P(k) spline table (kColossusSpline only).
  double colossus_table_shape(double k_h_mpc) const;

 private:
  struct Eh98 {
    double h, om0, ob0, theta;
    double fb, fc;  // Ω_b/Ω_m, Ω_c/Ω_m
    double keq, s, ksilk, ac, bc, ab, bb, bnode;
    Eh98(double h, double om0, double ob0, double tcmb);
    double operator()(double k_h) const;
  };
  double transfer_unchecked(double k_h) const;

  Eh98 eh_;
  bool zero_baryon_;
  double h_, om0_, ob0_, tcmb_, n_s_;
  double sound_horizon_mpc_h_ = 0;
  std::vector<double> table_x_, table_y_, table_m_;  // colossus: log10 k, log10 T² k^n_s, y''
  double norm_ = 1;
};

}  // namespace anacal::halo
