#pragma once
// A tangential-shear profile as its callers state it (`anacal-cli profile`, `anacal-cli fit
// catalog`, the server): catalogue paths, a centre and option texts. prepare_profile checks the
// settings and reads the sums files, compute_profile reads the catalogues and estimates the
// profile, write_profile_outputs writes the files; the commands only parse options and print.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "anacal/analysis/bins.h"
#include "anacal/analysis/model_grid.h"
#include "anacal/analysis/profile.h"
#include "anacal/analysis/profile_io.h"
#include "anacal/analysis/profile_sums.h"
#include "anacal/analysis/tangential.h"

namespace anacal::analysis {

struct ProfileRequest {
  std::vector<std::string> catalogues;   // FPFS catalogues (FITS) from `anacal-cli measure`
  std::optional<LensCenter> center;      // required with catalogues
  std::string bins = "linear:15:495:15";  // BinSpec
  bool bins_given = true;  // false with only sums files: the bins come from the files
  std::string bins_unit = "arcsec";  // arcsec | mpc (needs z_lens)
  double z_lens = 0;                 // 0 = not given
  std::string cosmology = "planck18", constants = "lenstronomy";  // for Mpc bins
  double pixel_scale = 0;  // arcsec / pixel; 0 = the catalogues' PIXSCALE
  std::string errors = "auto";  // auto (jackknife for >= 2 units, else shape) | none | shape | jackknife | bootstrap:N
  int group_size = 1;  // consecutive catalogues per resampling unit
  int sectors = 1;     // azimuthal sectors per unit
  // none | scene | shape: the catalogues are twin pairs (rotation 0, rotation 1 of core/sim), a
  // galaxy's shape noise repeated in its twin, so each pair is in one unit (group_size 1 becomes
  // 2; it must be even) and, for `scene` (positions turned by +90° about the centre), the second
  // catalogue's sectors are turned with it, so that a galaxy and its twin share a unit.
  std::string twins = "none";
  std::uint64_t seed = 1;  // bootstrap
  std::vector<std::string> sums_files;  // exact sums of earlier runs, added as units
  int subbin_nodes = 8;
  bool allow_outside_center = false;
};

struct ProfileRun {
  ProfileRequest request;
  RadialBins bins = RadialBins::paper_default();
  ModelGridOptions grid;
  std::string errors_text;  // "auto" resolved
  ErrorOptions errors;
  std::vector<SumsFile> sums_files;
  // After compute_profile:
  std::vector<ProfileSums> parts;  // one per resampling unit
  std::vector<std::string> names;  // of the units
  Profile profile;
  ProfileSums all;         // the stack
  Metadata meta;           // the profile header, up to "conventions"
  std::int64_t rows = 0, outside = 0, binned = 0;
  std::size_t units() const;  // resampling units (known after prepare_profile)
};

// Checks the settings (kInvalidArgument naming the option, as `anacal-cli profile` spells it)
// and reads the sums files; no catalogue is read yet.
ProfileRun prepare_profile(const ProfileRequest& request);
// Reads the catalogues, sums them per unit and estimates the profile with its errors.
void compute_profile(ProfileRun& run);
ProfileRun run_profile(const ProfileRequest& request);  // both

// The forward model of the stack (response-weighted galaxy nodes), bit for bit the model that
// read_model_csv gives back from the run's model file.
ProfileModel galaxy_model(const ProfileRun& run);

// "X,Y" in pixels (kInvalidArgument naming --center otherwise).
LensCenter parse_lens_center(std::string_view text);

struct ProfileOutputs {
  std::string profile;     // required
  ProfileTableOptions table;  // format, style, radius unit (profile_table_options)
  std::string model;       // "" = none
  std::string covariance;  // "" = none; needs jackknife or bootstrap errors
  std::string sums;        // "" = none
  bool overwrite = false;
};
// The profile table's options from the option texts (--format, --style, --radius-unit arcsec |
// mpc, as `anacal-cli profile` spells them): Mpc radii need --z-lens and use the run's cosmology
// and constants. kInvalidArgument naming the option.
ProfileTableOptions profile_table_options(const ProfileRequest& request, const std::string& path,
                                          const std::string& format, const std::string& style,
                                          const std::string& radius_unit);
// After compute_profile: "" if every bin has sources, else the warning naming the empty bins
// (their rows are n = 0 and NaN; the model and covariance files leave them out).
std::string empty_bins_warning(const ProfileRun& run);

// kInvalidArgument if a covariance is asked for without jackknife/bootstrap errors; kAlreadyExists
// if an output exists and !overwrite. Call before compute_profile to refuse before any work.
void check_profile_outputs(const ProfileRun& run, const ProfileOutputs& outputs);
// Sums, model and covariance first, the profile (whose header names them) last; each atomic.
// Empty bins are left out of the model and the covariance (named by their `empty_bins` line).
void write_profile_outputs(const ProfileRun& run, const ProfileOutputs& outputs);

}  // namespace anacal::analysis
