#pragma once
// Files of the profile analysis:
//  * the profile: one row per bin, columns
//      theta_lo,theta_hi,theta_mean,g_t,g_t_err,g_x,g_x_err,r_t,n_sources,
//      g_t_global,g_x_global,r_x,sum_r_t,sum_w
//    (arcsec; theta_mean is R_T-weighted; g_*_global use the global mean response), or CLMM's
//    names (radius_min,radius,radius_max,gt,gt_err,gx,gx_err,n_src, then ours); as ECSV (units
//    and a description per column, the metadata as `meta`), plain CSV (one header line, no
//    comments: what astropy's ascii.csv, pandas and numpy read) or commented CSV (the metadata
//    as `# key: value` lines first). A bin with no sources is a row with n = 0 and NaN values;
//  * the other files are CSV with `# key: value` comment lines:
//  * the model (`PROFILE.csv.model`): columns bin,theta,weight, the forward-model nodes of each
//    bin with weights summing to 1 per bin (ProfileModel); also usable as pseudo-galaxies
//    (θ, response) for any Σ R g / Σ R model;
//  * a covariance: N rows of N comma-separated values (row = bin), `#` comment lines allowed,
//    no column header.
// Writers are atomic (io::AtomicOutput) and refuse to overwrite unless asked.
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "anacal/analysis/model.h"
#include "anacal/analysis/profile.h"

namespace anacal::analysis {

// Ordered `# key: value` lines.
using Metadata = std::vector<std::pair<std::string, std::string>>;

// The commented-CSV profile in the default style (arcsec).
void write_profile_csv(const std::string& path, const Profile& profile, const Metadata& meta, bool overwrite = false);

enum class ProfileFormat { kCsv, kCommentedCsv, kEcsv };
enum class ProfileStyle { kAnacal, kClmm };
struct ProfileTableOptions {
  ProfileFormat format = ProfileFormat::kCommentedCsv;
  ProfileStyle style = ProfileStyle::kAnacal;
  // Radii in physical Mpc (each arcsec radius divided by arcsec_per_mpc, > 0); the default
  // style then names them r_lo, r_hi, r_mean (theta_* are always arcsec).
  bool radius_mpc = false;
  double arcsec_per_mpc = 0;
};
// "auto" (from the extension: .ecsv = ECSV, anything else = plain CSV), "csv", "commented-csv"
// or "ecsv"; kInvalidArgument naming --format otherwise.
ProfileFormat parse_profile_format(const std::string& text, const std::string& path);
ProfileStyle parse_profile_style(const std::string& text);  // "anacal" | "clmm"
// The profile as the table the options ask for: column names, units, descriptions, the bins.
void write_profile_table(const std::string& path, const Profile& profile, const Metadata& meta,
                         const ProfileTableOptions& options, bool overwrite = false);

// A CSV read back: metadata, column names and rows of numbers (nan and inf allowed).
struct CsvTable {
  std::string path;
  std::map<std::string, std::string> meta;
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  // kInvalidArgument naming the file and the column if absent.
  std::vector<double> column(const std::string& name) const;
  bool has(const std::string& name) const;
};
// kNotFound for a missing file; kInvalidArgument naming the line for a malformed one (no header,
// ragged rows, non-numbers, no rows).
CsvTable read_csv_table(const std::string& path);

void write_model_csv(const std::string& path, const ProfileModel& model, const Metadata& meta, bool overwrite = false);
// The bins come from the nodes' `bin` column with edges from `# theta_lo:` / `# theta_hi:`
// metadata lists written by write_model_csv.
ProfileModel read_model_csv(const std::string& path);

// Sums files: the exact per-unit ProfileSums (every ExactSum as 32 hex digits), so that profiles
// of separate runs (realisations, clusters) stack bit for bit. Lines after the `# key: value`
// header: `unit,U,NAME`, `outside,U,N`, `bin,U,B,COUNT,w,e_t,e_x,r_t,r_x,e_t2,e_x2,theta,r_t_theta`
// and `model,U,W0,W1,...` (all nodes of the grid).
void write_sums_file(const std::string& path, const std::vector<ProfileSums>& units,
                     const std::vector<std::string>& names, const Metadata& meta, bool overwrite = false);
struct SumsFile {
  std::map<std::string, std::string> meta;
  std::vector<std::string> names;
  std::vector<ProfileSums> units;
};
// kNotFound / kInvalidArgument (naming the line) for a missing or malformed file.
SumsFile read_sums_file(const std::string& path);

// A covariance file, the one format of the project: `anacal-cli profile --covariance-out`,
// `anacal-cli covariance` and the fits all use these two functions.
struct Covariance {
  std::size_t n = 0;
  std::vector<double> values;  // row-major N×N
  Metadata meta;               // the `# key: value` lines before the first row, in order
  double operator()(std::size_t i, std::size_t j) const { return values[i * n + j]; }
};
// The title line `# covariance of g_t, N x N, row = bin`, `meta`, then the rows in the shortest
// form that reads back to the same doubles. kInvalidArgument for a size other than N×N (N >= 1)
// or a non-finite value; atomic, kAlreadyExists unless overwrite.
void write_covariance_csv(const std::string& path, const Covariance& cov, const Metadata& meta, bool overwrite = false);
// The same text as a string (what the file holds); `path` only names it in messages.
std::string covariance_csv_text(const Covariance& cov, const Metadata& meta, const std::string& path = "");
// kNotFound for a missing file; kInvalidArgument naming the file (and line) for a ragged row, a
// non-number, a non-finite value, a non-square matrix or no rows; expected_n > 0 also checks the
// size ("the covariance has N rows, the profile has M bins"). Symmetry and positive
// definiteness are checked by the fit (fit::read_covariance_csv).
Covariance read_covariance_csv(const std::string& path, std::size_t expected_n = 0);

}  // namespace anacal::analysis
