#pragma once
// The one conversion of a v1::MeasureImageRequest into the core's pipeline::MeasureRequest,
// shared by MeasurementService.MeasureImage and JobService's measure jobs (a job and a direct call
// run the same code path). Paths are never re-quoted into settings text: the PSF, image and noise
// files are set on the typed settings, and every path the request names — ImageSource fields,
// output.server_output_path and observation.psf.file in the request's YAML or overrides — goes
// through env.paths (PathPolicy). The server's own default psf.file (daemon configuration) is the
// operator's and is not confined.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "anacal/config/settings.h"
#include "anacal/io/table.h"
#include "anacal/pipeline/measure.h"
#include "anacal/v1/measure.pb.h"
#include "service_env.h"

namespace anacal::server {

// An input file on this machine and the name the user knows it by.
struct MeasureInput {
  std::string path;
  std::string display_name;         // the client's file name for uploads, else the path
  std::string sha256;               // verified digest (uploads), empty = compute from the file
  std::shared_ptr<const void> hold; // keeps a spool file alive for the call
  bool upload = false;
};

// Turns an ImageSource into a file (uploads or server paths); `field` names it in errors.
using InputResolver = std::function<MeasureInput(const v1::ImageSource& source, const std::string& field)>;

// Server paths only, through env.paths (jobs outlive uploads: UNIMPLEMENTED for an upload_id).
// `no_root_hint` ends the message when the server allows no server paths (e.g. "; upload the file").
InputResolver server_path_resolver(const ServiceEnv& env, std::string no_root_hint = "");

struct PreparedMeasure {
  pipeline::MeasureRequest request;  // threads = the request's (0 = the caller's budget)
  MeasureInput image;
  std::vector<MeasureInput> inputs;  // image, PSF image, PSF grid cube, masking files, noise image (last): every file read
  MeasureInput mask, variance, star_catalog;  // the masking inputs (= image for its own planes), path empty = none
  MeasureInput psf_grid_cube;        // path empty without a PSF grid
  std::string server_output;         // confined output path, empty = stream back
  bool ecsv = false;                 // the catalogue format when written as a file
};

// Inputs, settings, renoising, output checks; kInvalidArgument / kPermissionDenied naming the field.
PreparedMeasure prepare_measure(const v1::MeasureImageRequest& request, const ServiceEnv& env,
                                const InputResolver& resolve);

// observation.psf.file, if the request changed it from the server default, through env.paths.
void confine_settings_paths(config::Settings& settings, const config::Settings& defaults, const PathPolicy& paths);

// The requested subset of columns (a copy into `out` only when a subset is asked for);
// kInvalidArgument naming an unknown column.
const io::Table& select_columns(const io::Table& table, const google::protobuf::RepeatedPtrField<std::string>& names,
                                io::Table& out);

// FITS or ECSV, via a temporary name (io's atomic writers).
void write_catalogue(const std::string& path, const io::Table& table, bool ecsv, bool overwrite);

// Rewrites a text of the summary that may name input files (MeasureImage: spool paths become the
// client's file names).
using SummaryTextScrub = std::function<std::string(std::string)>;

// The summary both paths report (the dry run fills its own subset), filled once: the PSF
// description and the warnings go through `scrub` when one is given.
void fill_measure_summary(const pipeline::MeasureOutcome& out, const pipeline::MeasureRequest& request,
                          v1::MeasureSummary& summary, const SummaryTextScrub& scrub = {});

}  // namespace anacal::server
