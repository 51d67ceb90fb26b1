// `anacal-cli measure IMAGE.fits [--local] ...`: detect and measure with the FPFS estimator and write
// the catalogue (AnaCal's columns) beside the image. The work is core/pipeline's measure_image, the
// same function the server runs, so local and remote results are identical. Without --local the
// image (and PSF / noise image) is uploaded to anacald, or named on the server with --server-path,
// and the catalogue file the server streams back is written here atomically.
#include <unistd.h>

#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <iomanip>
#include <optional>
#include <sstream>

#include "anacal/config/config_builder.h"
#include "anacal/core/error.h"
#include "anacal/core/chunk_worker.h"
#include "anacal/core/input_file.h"
#include "anacal/core/number_text.h"
#include "anacal/core/sha256.h"
#include "anacal/core/threads.h"
#include "anacal/io/atomic_file.h"
#include "anacal/io/table.h"
#include "anacal/mask/mask.h"
#include "anacal/pipeline/measure.h"
#include "anacal/psf/grid_psf.h"
#include "anacal/v1/measure.grpc.pb.h"
#include "anacal/wire_limits.h"
#include "commands.h"
#include "remote/remote.h"
#include "settings_options.h"

namespace anacal::cli {
namespace {

struct MeasureOptions {
  SettingsOptions settings;
  std::string image;
  bool local = false;
  std::string psf_file;
  std::string psf_grid;  // JSON cell layout naming a PSF cube (read here; remote: sent typed)
  // Numbers with a *_given flag: 0 is a value (refused where a positive one is needed by
  // number_rule(), at parse time), not "unset".
  double psf_fwhm = 0, psf_beta = 0;
  bool psf_fwhm_given = false, psf_beta_given = false;
  double noise_variance = 0;
  bool noise_variance_given = false;
  std::string noise_image;
  std::int64_t noise_seed = -1;
  bool no_renoise = false;
  double pixel_scale = 0;
  bool pixel_scale_given = false;
  double mag_zero = 0;
  bool mag_zero_given = false;
  std::string hdu;
  std::string output;
  bool output_given = false;  // -o '' is refused, not taken as "the default name"
  std::string format = "auto";
  bool overwrite = false;
  int threads = 0;
  bool server_path = false;
  bool dry_run = false;
  // Masking (issue 15 item 2): planes of other files or of IMAGE's file, bright stars, a preset.
  std::string mask, mask_hdu, mask_bits, star_catalog, variance, variance_hdu, planes;
  bool masking_given() const {
    return !mask.empty() || !mask_hdu.empty() || !mask_bits.empty() || !star_catalog.empty() || !variance.empty() ||
           !variance_hdu.empty() || !planes.empty();
  }
  // The image's WCS (core/pipeline/sky_frame.h); sent to anacald as MeasureImageRequest.wcs.
  bool ignore_wcs = false;
  std::string shear_frame = "pixel";
};

// The masking inputs of the options: --mask/--variance name files (default IMAGE's own file when
// only --mask-hdu/--variance-hdu is given); --planes lsst picks IMAGE, MASK and VARIANCE by EXTNAME
// (each unless given otherwise) and the LSST/HSC bad-pixel planes as mask bits (mask::lsst_mask_bits).
pipeline::MaskInputs masking_inputs(const MeasureOptions& o, io::HduSelector& image_hdu) {
  pipeline::MaskInputs m;
  const bool lsst = o.planes == "lsst";
  if (lsst && o.hdu.empty()) image_hdu = io::HduSelector::name("IMAGE");
  if (!o.mask.empty() || !o.mask_hdu.empty() || lsst) {
    m.mask_path = o.mask.empty() ? o.image : o.mask;
    m.mask_hdu = !o.mask_hdu.empty()          ? io::HduSelector::parse(o.mask_hdu)
                 : lsst && o.mask.empty()     ? io::HduSelector::name("MASK")
                                              : io::HduSelector::first_image();
  }
  m.mask_bits = o.mask_bits;
  m.lsst_bits = lsst;
  if (!o.variance.empty() || !o.variance_hdu.empty() || lsst) {
    m.variance_path = o.variance.empty() ? o.image : o.variance;
    m.variance_hdu = !o.variance_hdu.empty()      ? io::HduSelector::parse(o.variance_hdu)
                     : lsst && o.variance.empty() ? io::HduSelector::name("VARIANCE")
                                                  : io::HduSelector::first_image();
  }
  m.star_catalog_path = o.star_catalog;
  return m;
}

std::string masking_text(const pipeline::MaskSummary& m, const pipeline::ResolvedObservation& obs) {
  std::ostringstream s;
  s.precision(4);
  s << "masked " << m.counts.masked << " pixels (" << 100 * m.counts.masked_fraction() << "%: mask plane "
    << m.counts.pixel_mask << " with bits " << m.bits << ", star discs " << m.counts.star_disc << ", non-finite "
    << m.counts.non_finite << ")";
  if (m.variance_median) s << "; noise variance " << obs.noise_variance << " = variance plane median over unmasked pixels";
  return s.str();
}

std::string megabytes(std::int64_t bytes) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(1) << static_cast<double>(bytes) / 1e6 << " MB";
  return s.str();
}

// The dedicated options as --set overrides, applied after the user's --set (so they win), except
// the PSF file, which the caller sets on the typed settings (a file name is never re-quoted into
// settings text) or sends as an upload or a server path.
std::vector<std::string> dedicated_overrides(const MeasureOptions& o) {
  std::vector<std::string> out;
  auto add = [&](const std::string& key, const std::string& value) { out.push_back(key + "=" + value); };
  if (o.psf_file.empty() && (o.psf_fwhm_given || o.psf_beta_given)) {
    add("observation.psf.model", "moffat");
    if (o.psf_fwhm_given) add("observation.psf.fwhm", core::format_significant(o.psf_fwhm, 17));
    if (o.psf_beta_given) add("observation.psf.beta", core::format_significant(o.psf_beta, 17));
  }
  if (o.noise_variance_given) add("observation.noise_variance", core::format_significant(o.noise_variance, 17));
  if (o.pixel_scale_given) add("observation.pixel_scale", core::format_significant(o.pixel_scale, 17));
  if (o.mag_zero_given) add("observation.mag_zero", core::format_significant(o.mag_zero, 17));
  return out;
}

struct OutputTarget {
  std::string format;  // fits | ecsv
  std::string path;    // "-" = stdout
};

OutputTarget output_target(const MeasureOptions& o) {
  if (o.output_given && o.output.empty())
    core::fail(core::ErrorCode::kInvalidArgument, "-o/--output: empty path (give a file name, or - for stdout)");
  OutputTarget t{o.format, o.output};
  if (t.format == "auto") t.format = t.path.size() > 5 && t.path.substr(t.path.size() - 5) == ".ecsv" ? "ecsv" : "fits";
  if (t.path == "-" && o.format == "auto") t.format = "ecsv";
  if (t.path.empty()) t.path = pipeline::default_catalogue_path(o.image, t.format == "ecsv" ? ".ecsv" : ".fits");
  if (t.path == "-" && t.format != "ecsv")
    core::fail(core::ErrorCode::kInvalidArgument, "-o - writes to stdout, which needs --format ecsv");
  return t;
}

std::string summary_line(const std::string& image, std::int64_t nx, std::int64_t ny, std::int64_t detections,
                         std::int64_t w_positive, double g1, double g2, double sigma0, const std::string& renoise,
                         int threads, double seconds, const std::string& output) {
  std::ostringstream msg;
  msg.precision(4);
  msg << image << ": " << nx << "x" << ny << ", " << detections << " detections, ";
  // Without a row of w > 0 there is no estimate: say so rather than print g1 = nan.
  if (w_positive > 0 && std::isfinite(g1) && std::isfinite(g2))
    msg << w_positive << " with w > 0, g1 = " << g1 << ", g2 = " << g2;
  else
    msg << "no usable detections (none with w > 0), no shear estimate";
  msg << ", sigma0 = " << sigma0 << ", renoise " << renoise << ", " << threads << " threads, " << seconds
      << " s -> " << output;
  return msg.str();
}

std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) core::fail(core::ErrorCode::kNotFound, "--config " + path + ": cannot be read");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Before any upload or measurement: the output must not be one of the local inputs (with
// --overwrite it would be replaced by the catalogue), and its directory must exist and be writable.
void check_output_before_work(const MeasureOptions& o, const OutputTarget& target, std::vector<std::string> inputs) {
  if (o.dry_run || target.path == "-") return;
  for (const auto& file : o.settings.config_files) inputs.push_back(file);
  io::check_output_not_input(target.path, inputs);
  io::check_output_path(target.path, o.overwrite);
}

// ---- remote -------------------------------------------------------------------------------------

// Uploads one file: the header, 1 MiB chunks hashed as they go, and the SHA-256 in the trailer
// (one pass over the file); returns the upload id.
std::string upload_file(v1::MeasurementService::Stub& stub, const std::string& path, const GlobalOptions& global,
                        remote::ProgressDisplay& display) {
  // A regular file (checked on the descriptor), read up to its size at open: a FIFO or a device
  // would block or never end.
  core::InputFile in(path);
  const std::int64_t size = in.size();
  remote::Call call(global.remote, std::chrono::hours(1));
  v1::UploadImageResponse response;
  auto writer = stub.UploadImage(&call.context(), &response);
  v1::UploadImageRequest msg;
  auto* h = msg.mutable_header();
  h->set_file_name(std::filesystem::path(path).filename().string());
  h->set_total_bytes(static_cast<std::int64_t>(size));
  h->set_content_type("application/fits");
  core::Sha256 sha;
  core::ChunkWorker hasher([&](const std::string& c) { sha.update(c.data(), c.size()); });
  const auto t0 = std::chrono::steady_clock::now();
  bool open = writer->Write(msg);
  v1::UploadImageRequest chunk;
  std::int64_t sent = 0;
  auto last = t0;
  try {
    while (open) {
      std::string& buf = *chunk.mutable_chunk();  // read straight into the message
      buf = hasher.recycled();
      buf.resize(wire::kChunkBytes);
      const std::size_t n = in.read(buf.data(), buf.size());
      if (n == 0) break;
      buf.resize(n);
      open = writer->Write(chunk);
      hasher.push(std::move(buf));  // serialised by now; hashed on a second thread
      sent += static_cast<std::int64_t>(n);
      const auto now = std::chrono::steady_clock::now();
      if (now - last >= std::chrono::milliseconds(250) || sent == size) {
        v1::Progress p;
        p.set_stage("upload");
        p.set_done(sent);
        p.set_total(size);
        const double el = std::chrono::duration<double>(now - t0).count();
        p.set_elapsed_s(el);
        p.set_eta_s(sent > 0 ? el * (static_cast<double>(size) - sent) / sent : -1);
        display.progress(p);
        last = now;
      }
    }
  } catch (const core::Error&) {  // a read error or a file truncated during the upload
    call.context().TryCancel();
    (void)writer->Finish();
    throw;
  }
  hasher.finish();
  if (open) {
    v1::UploadImageRequest trailer;
    trailer.mutable_trailer()->set_sha256(sha.hex_digest());
    if (writer->Write(trailer)) writer->WritesDone();
  }
  remote::check(writer->Finish(), "UploadImage " + path, global.remote);
  return response.upload_id();
}

void delete_upload(v1::MeasurementService::Stub& stub, const std::string& id, const GlobalOptions& global) {
  remote::Call call(global.remote, std::chrono::seconds(15));
  v1::DeleteUploadResponse r;
  v1::DeleteUploadRequest req;
  req.set_upload_id(id);
  (void)stub.DeleteUpload(&call.context(), req, &r);  // best effort: the spool TTL cleans up otherwise
}

// Remote masking: planes of IMAGE's own file travel as ImageSource.mask_hdu / mask_bits / weight_hdu,
// files of their own as MeasureImageRequest.mask / variance / star_catalog (uploaded or server
// paths); the server reads them as --local does. Plane names and the lsst preset's bits are
// resolved here from the mask header of the local file (numbers only with --server-path).
using SourceFn = std::function<void(const std::string&, v1::ImageSource*)>;
void set_remote_masking(const MeasureOptions& o, v1::MeasureImageRequest& req, const SourceFn& source) {
  io::HduSelector image_hdu = io::HduSelector::parse(o.hdu);
  const pipeline::MaskInputs m = masking_inputs(o, image_hdu);
  v1::ImageSource& image = *req.mutable_image();
  if (o.planes == "lsst" && o.hdu.empty()) image.set_hdu("IMAGE");
  if (!o.star_catalog.empty() && !o.server_path && !core::InputFile(o.star_catalog, "star catalogue").starts_with("SIMPLE  ="))
    core::fail(core::ErrorCode::kInvalidArgument, "--star-catalog " + o.star_catalog +
                                                      ": only FITS star catalogues are uploaded to anacald; convert it "
                                                      "or add --local");
  if (!m.mask_path.empty()) {
    const std::string hdu = !o.mask_hdu.empty() ? o.mask_hdu : o.mask.empty() ? "MASK" : "";
    std::uint32_t bits32 = 0;
    const bool number = !m.mask_bits.empty() && std::isdigit(static_cast<unsigned char>(m.mask_bits[0]));
    if (!m.mask_bits.empty() || m.lsst_bits) {
      if (!number && o.server_path)
        core::fail(core::ErrorCode::kUnimplemented,
                   "mask-plane names and --planes lsst bits are resolved from the local file's header: with "
                   "--server-path give --mask-bits as a number");
      const io::Header header = number ? io::Header() : io::read_header(m.mask_path, io::HduSelector::parse(hdu));
      const mask::MaskBits bits = !m.mask_bits.empty() ? mask::parse_mask_bits(m.mask_bits, header)
                                                       : mask::lsst_mask_bits(header);
      if (*bits > 0xFFFFFFFFu)
        core::fail(core::ErrorCode::kInvalidArgument, "--mask-bits " + mask::describe(bits) +
                                                          ": anacald takes the low 32 bits only (ImageSource.mask_bits)");
      bits32 = static_cast<std::uint32_t>(*bits);
    }
    if (o.mask.empty()) {
      image.set_mask_hdu(hdu);
      image.set_mask_bits(bits32);
    } else {
      source(o.mask, req.mutable_mask());
      req.mutable_mask()->set_hdu(hdu);
      req.mutable_mask()->set_mask_bits(bits32);
    }
  } else if (!m.mask_bits.empty()) {
    core::fail(core::ErrorCode::kInvalidArgument, "--mask-bits selects bits of a mask plane: give --mask or --mask-hdu");
  }
  if (!m.variance_path.empty()) {
    const std::string hdu = !o.variance_hdu.empty() ? o.variance_hdu : o.variance.empty() ? "VARIANCE" : "";
    if (o.variance.empty()) {
      image.set_weight_hdu(hdu);
    } else {
      source(o.variance, req.mutable_variance());
      req.mutable_variance()->set_hdu(hdu);
    }
  }
  if (!o.star_catalog.empty()) source(o.star_catalog, req.mutable_star_catalog());
}

void run_measure_remote(const MeasureOptions& o, const GlobalOptions& global) {
  // A PSF grid's layout JSON is read here, with --local's checks and messages, before any upload;
  // it travels typed (PsfGrid's edges) and its cube as an upload or, with --server-path, as the
  // path the layout names (then a path on the server).
  std::optional<psf::GridLayoutFile> grid;
  if (!o.psf_grid.empty()) grid.emplace(psf::read_grid_layout(o.psf_grid));
  const OutputTarget target = output_target(o);
  // Fail on a bad output before any upload; the temporary file (beside it) is created only once
  // the measurement call, with its Ctrl-C handling, is under way. With --server-path the inputs are
  // the server's files (the server checks its own output against them), the layout JSON excepted.
  check_output_before_work(o, target,
                           o.server_path ? std::vector<std::string>{o.psf_grid}
                                         : std::vector<std::string>{o.image, o.psf_file, o.noise_image, o.mask, o.variance,
                                                                    o.star_catalog, o.psf_grid,
                                                                    grid ? grid->cube_path : std::string()});
  if (!o.server_path) {  // what the server would refuse after the upload: FIFOs, devices, truncated files
    pipeline::check_fits_input(o.image, "image");
    if (!o.psf_file.empty()) pipeline::check_fits_input(o.psf_file, "PSF");
    if (!o.noise_image.empty()) pipeline::check_fits_input(o.noise_image, "noise image");
    if (!o.mask.empty()) pipeline::check_fits_input(o.mask, "mask");
    if (!o.variance.empty()) pipeline::check_fits_input(o.variance, "variance plane");
    if (!o.star_catalog.empty()) pipeline::check_fits_input(o.star_catalog, "star catalogue");
    if (grid) pipeline::check_fits_input(grid->cube_path, "PSF grid cube");
  }
  std::unique_ptr<io::AtomicOutput> atomic;

  auto stub = v1::MeasurementService::NewStub(remote::make_channel(global.remote));
  remote::ProgressDisplay display(global.remote.progress, global.quiet);
  std::vector<std::string> uploads;
  struct Cleanup {
    std::function<void()> f;
    ~Cleanup() { f(); }
  } cleanup{[&] {
    for (const auto& id : uploads) delete_upload(*stub, id, global);
  }};
  auto source = [&](const std::string& path, v1::ImageSource* s) {
    if (o.server_path) {
      s->set_server_path(path);
    } else {
      uploads.push_back(upload_file(*stub, path, global, display));
      s->set_upload_id(uploads.back());
    }
  };

  v1::MeasureImageRequest req;
  req.set_request_id("cli-" + std::to_string(::getpid()) + "-" +
                     std::to_string(std::chrono::system_clock::now().time_since_epoch().count()));
  req.mutable_image()->set_hdu(o.hdu);
  if (o.masking_given()) set_remote_masking(o, req, source);  // its refusals come before the image's upload
  source(o.image, req.mutable_image());
  auto* est = req.mutable_estimator();
  for (const auto& file : o.settings.config_files) est->add_yaml(read_text_file(file));
  for (const auto& s : o.settings.overrides) est->add_overrides(s);
  // The dedicated options as the typed fields the Python client sets (they win over --set there,
  // as here); only --config and --set travel as text.
  if (o.settings.preset == "anacal071")
    est->mutable_fpfs()->set_preset(v1::ESTIMATOR_PRESET_ANACAL_071);
  else if (o.settings.preset == "paper_table1")
    est->mutable_fpfs()->set_preset(v1::ESTIMATOR_PRESET_PAPER_TABLE1);
  else if (!o.settings.preset.empty())
    est->add_overrides("preset=" + o.settings.preset);  // the server names what it knows
  if (o.noise_variance_given) est->set_noise_variance(o.noise_variance);
  if (o.pixel_scale_given) est->set_pixel_scale(o.pixel_scale);
  if (o.mag_zero_given) est->set_mag_zero(o.mag_zero);
  if (!o.psf_file.empty()) {
    req.mutable_psf()->set_model(v1::PSF_MODEL_IMAGE);
    source(o.psf_file, req.mutable_psf()->mutable_image());
  } else if (o.psf_fwhm_given || o.psf_beta_given) {
    req.mutable_psf()->set_model(v1::PSF_MODEL_MOFFAT);
    if (o.psf_fwhm_given) req.mutable_psf()->set_fwhm(o.psf_fwhm);  // 0 = the server's value
    if (o.psf_beta_given) req.mutable_psf()->set_beta(o.psf_beta);
  }
  if (grid) {
    v1::PsfGrid* g = req.mutable_psf_grid();
    for (double e : grid->layout.x_edges) g->add_x_edges(e);
    for (double e : grid->layout.y_edges) g->add_y_edges(e);
    g->set_layout_file_name(o.psf_grid);  // messages and the PSFGRID card as with --local
    g->set_layout_sha256(grid->layout_sha256);
    source(grid->cube_path, g->mutable_cube());
  }
  if (!o.noise_image.empty()) {
    req.set_renoise(v1::RENOISE_MODE_NOISE_IMAGE);
    source(o.noise_image, req.mutable_noise());
  } else if (o.no_renoise) {
    req.set_renoise(v1::RENOISE_MODE_NONE);
  } else {
    req.set_renoise(v1::RENOISE_MODE_SEED);
    req.set_noise_seed(o.noise_seed >= 0 ? static_cast<std::uint64_t>(o.noise_seed) : 0);
    if (o.noise_seed < 0)
      note(global, "renoising with a generated noise image (seed 0); give --noise-image, --noise-seed or --no-renoise");
  }
  req.set_threads(o.threads);
  req.mutable_wcs()->set_ignore_wcs(o.ignore_wcs);
  req.mutable_wcs()->set_shear_frame(o.shear_frame == "sky" ? v1::SHEAR_FRAME_SKY : v1::SHEAR_FRAME_PIXEL);
  req.mutable_output()->set_format(target.format == "ecsv" ? v1::OUTPUT_FORMAT_ECSV : v1::OUTPUT_FORMAT_FITS);
  req.mutable_output()->set_overwrite(o.overwrite);
  req.set_dry_run(o.dry_run);

  remote::Call call(global.remote, std::chrono::hours(24));
  if (target.path != "-" && !o.dry_run) atomic = std::make_unique<io::AtomicOutput>(target.path, o.overwrite);
  std::ofstream file;
  if (atomic) {
    file.open(atomic->temp_path(), std::ios::binary | std::ios::trunc);
    if (!file) core::fail(core::ErrorCode::kPermissionDenied, target.path + ": cannot write " + atomic->temp_path());
  }
  std::ostream& sink = atomic ? static_cast<std::ostream&>(file) : std::cout;
  core::Sha256 sha;
  std::int64_t written = 0;
  std::string expected_sha;
  v1::MeasureSummary summary;
  bool have_summary = false;
  auto reader = stub->MeasureImage(&call.context(), req);
  for (v1::MeasureEvent e; reader->Read(&e);) {
    switch (e.event_case()) {
      case v1::MeasureEvent::kProgress: display.progress(e.progress()); break;
      case v1::MeasureEvent::kLog: display.log(e.log()); break;
      case v1::MeasureEvent::kFile: {
        const auto& f = e.file();
        if (f.offset() != written)
          core::fail(core::ErrorCode::kDataLoss, "MeasureImage: catalogue chunk at offset " + std::to_string(f.offset()) +
                                                     ", expected " + std::to_string(written));
        sink.write(f.data().data(), static_cast<std::streamsize>(f.data().size()));
        sha.update(f.data().data(), f.data().size());
        written += static_cast<std::int64_t>(f.data().size());
        if (f.last()) expected_sha = f.sha256();
        break;
      }
      case v1::MeasureEvent::kSummary:
        summary = e.summary();
        have_summary = true;
        break;
      default: break;
    }
  }
  const grpc::Status status = reader->Finish();
  display.finish();
  remote::check(status, "MeasureImage " + o.image, global.remote);
  if (o.dry_run) {
    if (!have_summary) core::fail(core::ErrorCode::kDataLoss, "MeasureImage: the dry run ended without a summary");
    std::cout << o.image << ": " << summary.nx() << "x" << summary.ny() << ", dry run on "
              << remote::target(global.remote).display << ": inputs and settings valid, " << summary.threads()
              << " threads, estimated peak memory " << megabytes(summary.memory_estimate_bytes()) << "; nothing measured\n";
    return;
  }
  sink.flush();
  if (!sink) core::fail(core::ErrorCode::kResourceExhausted, target.path + ": writing the catalogue failed (disk full?)");
  if (!have_summary || expected_sha.empty())
    core::fail(core::ErrorCode::kDataLoss, "MeasureImage: the stream ended without the whole catalogue and summary");
  if (sha.hex_digest() != expected_sha)
    core::fail(core::ErrorCode::kDataLoss, "MeasureImage: catalogue SHA-256 mismatch (the file was not written)");
  if (atomic) {
    file.close();
    atomic->commit();
  }
  if (grid)
    note(global, "PSF: " + summary.psf_description() + " for detection and the noise covariance; PSF grid " +
                     std::to_string(grid->layout.n_cells_x) + "x" + std::to_string(grid->layout.n_cells_y) + " (" +
                     std::filesystem::path(o.psf_grid).filename().string() +
                     ") for each source's measurement (column psf_cell)");
  note(global, summary_line(o.image, summary.nx(), summary.ny(), summary.detections(), summary.w_positive(), summary.g1(),
                            summary.g2(), summary.sigma0(), summary.renoising(), summary.threads(),
                            summary.timings().total_s(), target.path) +
                   " (server " + remote::target(global.remote).display + ")");
  if (global.verbose) {
    std::ostringstream t;
    t.precision(3);
    const auto& tm = summary.timings();
    t << "server timings: queued " << tm.queued_s() << " s, read + checksums " << tm.read_s() << " s, set-up " << tm.setup_s()
      << " s, compute " << tm.compute_s() << " s, write " << tm.write_s() << " s, total " << tm.total_s()
      << " s; PSF: " << summary.psf_description();
    note(global, t.str());
  }
}

void run_measure(const MeasureOptions& o, const GlobalOptions& global) {
  if (!o.local) return run_measure_remote(o, global);
  if (o.server_path) core::fail(core::ErrorCode::kInvalidArgument, "--server-path names files on the server; drop --local");
  SettingsOptions layered = o.settings;
  // Dedicated options are --set overrides applied last, so they win over --config files and --set.
  for (const auto& s : dedicated_overrides(o)) layered.overrides.push_back(s);

  pipeline::MeasureRequest req;
  req.image_path = o.image;
  req.hdu = io::HduSelector::parse(o.hdu);
  req.masking = masking_inputs(o, req.hdu);
  req.settings = layered.build();
  if (!o.psf_file.empty()) {
    req.settings.observation.psf.model = "image";
    req.settings.observation.psf.file = o.psf_file;
    config::validate(req.settings);
  }
  req.psf_grid_path = o.psf_grid;
  req.threads = o.threads;
  req.wcs.ignore = o.ignore_wcs;
  req.wcs.shear_frame = pipeline::parse_shear_frame(o.shear_frame);
  if (!o.noise_image.empty()) {
    req.renoise = pipeline::RenoiseMode::kNoiseImage;
    req.noise_image_path = o.noise_image;
  } else if (o.no_renoise) {
    req.renoise = pipeline::RenoiseMode::kNone;
  } else {
    req.renoise = pipeline::RenoiseMode::kSeed;
    req.noise_seed = o.noise_seed >= 0 ? static_cast<std::uint64_t>(o.noise_seed) : 0;
    if (o.noise_seed < 0)
      note(global, "renoising with a generated noise image (seed 0); give --noise-image, --noise-seed or --no-renoise");
  }
  if (req.settings.observation.psf.model != "image" && !o.psf_fwhm_given && !o.psf_beta_given)
    note(global, "PSF: the configured model (" + req.settings.observation.psf.model +
                     " fwhm=" + core::format_significant(req.settings.observation.psf.fwhm, 17) + "); give --psf or --psf-fwhm/--psf-beta for your data");

  const OutputTarget target = output_target(o);
  const std::string& format = target.format;
  const std::string& output = target.path;
  check_output_before_work(o, target, {o.image, o.noise_image, o.psf_grid,
                                       o.psf_grid.empty() ? std::string() : psf::grid_psf_cube_path(o.psf_grid),
                                       req.settings.observation.psf.model == "image" ? req.settings.observation.psf.file
                                                                                     : std::string(),
                                       o.mask, o.variance, o.star_catalog});

  if (o.dry_run) {
    const pipeline::MemoryEstimate m = pipeline::estimate_measure_memory(req);
    std::cout << o.image << ": " << m.nx << "x" << m.ny << ", dry run: settings valid, "
              << core::resolve_threads(req.threads) << " threads, estimated peak memory " << pipeline::describe(m)
              << "; nothing measured\n";
    return;
  }
  const pipeline::MeasureOutcome out = pipeline::measure_image(req);
  for (const auto& w : out.warnings) note(global, "warning: " + w);
  if (!out.psf_grid_description.empty())
    note(global, "PSF: " + out.psf_description + " for detection and the noise covariance; PSF " +
                     out.psf_grid_description + " for each source's measurement (column psf_cell)");
  if (format == "ecsv") {
    io::write_ecsv(output, out.catalogue, o.overwrite);
  } else {
    io::TableWriteOptions wo;
    wo.overwrite = o.overwrite;
    io::write_fits_table(output, out.catalogue, wo);
  }
  note(global, summary_line(o.image, out.nx, out.ny, static_cast<std::int64_t>(out.process.detections),
                            static_cast<std::int64_t>(out.process.w_positive), out.shear.g1, out.shear.g2,
                            out.estimator.sigmas.sigma0, fpfs::to_string(out.process.renoising), out.process.threads,
                            out.total_seconds, output));
  if (req.masking.any() || out.masking.counts.masked > 0) note(global, masking_text(out.masking, out.observation));
  if (global.verbose) {
    std::ostringstream t;
    t.precision(3);
    t << "timings: read + checksums " << out.read_seconds << " s, PSF + estimator set-up " << out.setup_seconds
      << " s, noise " << out.process.noise_seconds << " s, detection " << out.process.detection_seconds
      << " s, measurement " << out.process.measurement_seconds << " s, total " << out.total_seconds << " s";
    note(global, t.str());
  }
}

}  // namespace

void register_measure(CLI::App& app, const GlobalOptions& global) {
  auto o = std::make_shared<MeasureOptions>();
  CLI::App* cmd = app.add_subcommand("measure", "Detect and measure galaxy shapes with FPFS (AnaCal 0.7.1)");
  cmd->add_option("image", o->image, "FITS image")->required();
  cmd->add_flag("--local", o->local, "Run the core in this process (no anacald)");
  cmd->add_flag("--server-path", o->server_path,
                "IMAGE, --psf, --noise-image, --mask, --variance, --star-catalog and the --psf-grid cube are paths "
                "on the server (under its allowed roots); no upload");
  auto* psf = cmd->add_option("--psf", o->psf_file, "PSF image (FITS); centred, cropped/padded to npix, sum 1");
  using config::NumberRule;
  cmd->add_option("--psf-grid", o->psf_grid,
                  "PSF grid layout (JSON naming a FITS cube, one PSF per cell) for the measurement of each "
                  "source; --psf (or the configured PSF) stays the average PSF for detection");
  cmd->add_option("--psf-fwhm", o->psf_fwhm, "Moffat PSF FWHM in arcsec")
      ->excludes(psf)
      ->check(number_rule("--psf-fwhm", NumberRule::kPositive))
      ->each([o](const std::string&) { o->psf_fwhm_given = true; });
  cmd->add_option("--psf-beta", o->psf_beta, "Moffat PSF beta")
      ->excludes(psf)
      ->check(number_rule("--psf-beta", NumberRule::kFinite))
      ->each([o](const std::string&) { o->psf_beta_given = true; });
  cmd->add_option("--noise-variance", o->noise_variance,
                  "Per-pixel noise variance, > 0 (default: header NOISEVAR/VARIANCE, else estimated)")
      ->check(number_rule("--noise-variance", NumberRule::kPositive))
      ->each([o](const std::string&) { o->noise_variance_given = true; });
  auto* ni = cmd->add_option("--noise-image", o->noise_image, "Pure-noise image for renoising (same shape)");
  auto* ns = cmd->add_option("--noise-seed", o->noise_seed, "Renoise with a generated noise image from this seed")
                 ->check(number_rule("--noise-seed", config::NumberRule::kNonNegative))
                 ->excludes(ni);
  cmd->add_flag("--no-renoise", o->no_renoise, "No renoising (no noise-bias correction)")->excludes(ni)->excludes(ns);
  cmd->add_option("--pixel-scale", o->pixel_scale, "Pixel scale in arcsec, > 0 (default: from the header)")
      ->check(number_rule("--pixel-scale", NumberRule::kPositive))
      ->each([o](const std::string&) { o->pixel_scale_given = true; });
  cmd->add_option("--mag-zero", o->mag_zero, "Magnitude zero point (default 30)")
      ->check(number_rule("--mag-zero", NumberRule::kFinite))
      ->each([o](const std::string&) { o->mag_zero_given = true; });
  cmd->add_option("--hdu", o->hdu, "HDU index (0 = primary) or EXTNAME (default: the first 2-D image)");
  cmd->add_option("-o,--output", o->output, "Catalogue file (default IMAGE_anacal.fits beside the image; - = stdout)")
      ->each([o](const std::string&) { o->output_given = true; });
  cmd->add_option("--format", o->format, "fits, ecsv, or auto (from the output name)")
      ->check(CLI::IsMember({"auto", "fits", "ecsv"}));
  cmd->add_flag("--overwrite", o->overwrite, "Replace an existing catalogue");
  cmd->add_flag("--dry-run", o->dry_run,
                "Check inputs, settings and limits and print the estimated peak memory; measure nothing");
  cmd->add_option("--threads", o->threads, "Worker threads (0 = the CPUs this process may use)")
      ->check(number_rule("--threads", 0, 1024));
  cmd->add_option("--mask", o->mask, "Pixel mask plane (FITS image, the image's shape); nonzero = masked, or see --mask-bits")
      ->each([o](const std::string& v) {
        if (v.empty()) core::fail(core::ErrorCode::kInvalidArgument, "--mask: empty path");
      });
  cmd->add_option("--mask-hdu", o->mask_hdu, "HDU of the mask plane: index or EXTNAME (default: of --mask, else IMAGE's file)");
  cmd->add_option("--mask-bits", o->mask_bits,
                  "Mask values that mask a pixel: a bit mask (decimal or 0x hex) or plane names BAD,SAT,... (MP_* cards); "
                  "default any nonzero");
  cmd->add_option("--star-catalog", o->star_catalog,
                  "Bright stars: FITS table (or CSV) with columns x, y, r in pixels; discs masked by AnaCal's rule");
  cmd->add_option("--variance", o->variance,
                  "Variance plane (FITS image); its median over unmasked pixels is the noise variance");
  cmd->add_option("--variance-hdu", o->variance_hdu, "HDU of the variance plane (default: of --variance, else IMAGE's file)");
  cmd->add_option("--planes", o->planes,
                  "Preset: lsst = IMAGE, MASK, VARIANCE planes of IMAGE's file by EXTNAME, mask bits BAD|SAT|INTRP|CR|EDGE|SUSPECT|NO_DATA")
      ->check(CLI::IsMember({"lsst"}));
  // World coordinates: the tolerances are pipeline/sky_frame.h's (docs/design/wcs.md).
  cmd->add_flag("--ignore-wcs", o->ignore_wcs,
                "Do not use the image's WCS: pixel scale from --pixel-scale or PIXSCALE, ra/dec NaN, no WCS checks. "
                "Without it a celestial WCS sets the pixel scale (its Jacobian at the image centre) and the image is "
                "refused (exit 3) if that scale varies by more than 1 % to a corner, the pixels are not square to "
                "0.1 %, or --pixel-scale/PIXSCALE differs from it by more than 0.1 %");
  cmd->add_option("--shear-frame", o->shear_frame,
                  "pixel (default, AnaCal's: e1 > 0 along x, e2 > 0 along x = y) or sky (the local (east, north) "
                  "frame at each source: e1 > 0 east-west, e2 > 0 north-east/south-west; needs the WCS)")
      ->check(CLI::IsMember({"pixel", "sky"}));
  o->settings.add_to(*cmd);
  cmd->callback([o, &global] { run_measure(*o, global); });
}

}  // namespace anacal::cli
