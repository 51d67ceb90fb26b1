#include "proto_convert.h"

#include "anacal/core/error.h"
#include "anacal/core/number_text.h"
#include "anacal/fit/fit_io.h"
#include "anacal/proto_convert/field_rules.h"
#include "anacal/proto_convert/fit.h"
#include "anacal/proto_repeated.h"

namespace anacal::server {
namespace {

using core::ErrorCode;
using proto_convert::bad_field;
using proto_convert::or_default;

std::string input_path(const v1::ImageSource& source, const ServiceEnv& env, const std::string& field) {
  if (source.has_server_path()) return env.paths.input(source.server_path()).string();
  if (source.has_upload_id())
    core::fail(ErrorCode::kUnimplemented, field + ": uploads are not accepted here; give a server_path");
  bad_field(field + ": no server_path given");
}

}  // namespace

pipeline::SimulationRequest simulation_request(const v1::SimulateFieldRequest& in, const ServiceEnv& env) {
  pipeline::SimulationRequest r;
  const auto& f = in.field();
  switch (in.kind_case()) {
    case v1::SimulateFieldRequest::kCluster: {
      r.kind = pipeline::SimulationKind::kCluster;
      const auto& c = in.cluster();
      r.mass = or_default(c.mass(), 1e15);
      r.concentration = c.concentration();
      r.z_lens = or_default(c.z_lens(), 0.25);
      r.z_source = or_default(c.z_source(), 1.0);
      switch (c.lens_mode()) {
        case v1::LENS_MODE_XLENS: r.lens_mode = "xlens"; break;
        case v1::LENS_MODE_NO_KAPPA: r.lens_mode = "no-kappa"; break;
        case v1::LENS_MODE_XLENS_NO_KAPPA: r.lens_mode = "xlens-no-kappa"; break;
        case v1::LENS_MODE_UNSPECIFIED:
        case v1::LENS_MODE_EXACT: r.lens_mode = "exact"; break;
        default: bad_field("cluster.lens_mode: unknown value " + std::to_string(c.lens_mode()));
      }
      r.halo_x = c.halo_x();
      r.halo_y = c.halo_y();
      r.size = or_default<std::int64_t>(f.size(), 5000);
      break;
    }
    case v1::SimulateFieldRequest::kConstantShear: {
      r.kind = pipeline::SimulationKind::kConstantShear;
      const auto& s = in.constant_shear();
      r.g = s.g();
      r.component = or_default(s.component(), 1);
      r.sign = s.sign().empty() ? "+" : s.sign();
      r.kappa = s.kappa();
      r.size = or_default<std::int64_t>(f.size(), 4000);
      break;
    }
    default: bad_field("kind: give cluster or constant_shear");
  }
  r.seed = f.seed();
  r.rotation = f.rotation();
  switch (f.twin()) {
    case v1::TWIN_UNSPECIFIED:
    case v1::TWIN_SCENE: r.twin = "scene"; break;
    case v1::TWIN_SHAPE: r.twin = "shape"; break;
    default: bad_field("field.twin: unknown value " + std::to_string(f.twin()));
  }
  r.shear_sign = or_default(f.shear_sign(), 1);
  switch (f.layout()) {
    case v1::LAYOUT_UNSPECIFIED:
    case v1::LAYOUT_RANDOM: r.layout = "random"; break;
    case v1::LAYOUT_RANDOM_DISK: r.layout = "random_disk"; break;
    case v1::LAYOUT_GRID: r.layout = "grid"; break;
    case v1::LAYOUT_HEX: r.layout = "hex"; break;
    default: bad_field("field.layout: unknown value " + std::to_string(f.layout()));
  }
  switch (f.population()) {
    case v1::POPULATION_UNSPECIFIED:
    case v1::POPULATION_CATSIM: r.population = "catsim"; break;
    case v1::POPULATION_FIXED: r.population = "fixed"; break;
    case v1::POPULATION_CATALOG:
      r.population = "catalog";
      r.catalog_path = input_path(f.catalog(), env, "field.catalog");
      break;
    default: bad_field("field.population: unknown value " + std::to_string(f.population()));
  }
  switch (f.fixed_morphology()) {
    case v1::MORPHOLOGY_UNSPECIFIED:
    case v1::MORPHOLOGY_EXPONENTIAL: r.fixed_morphology = "exp"; break;
    case v1::MORPHOLOGY_DEVAUCOULEURS: r.fixed_morphology = "dev"; break;
    case v1::MORPHOLOGY_BULGE_DISK: r.fixed_morphology = "bd"; break;
    default: bad_field("field.fixed_morphology: unknown value " + std::to_string(f.fixed_morphology()));
  }
  r.fixed_hlr = or_default(f.fixed_hlr(), 0.5);
  r.fixed_mag = f.has_fixed_mag() ? f.fixed_mag() : 17.0;
  r.density = f.density();
  r.spacing = or_default(f.spacing(), 12.0);
  r.pixel_centres = f.pixel_centres();
  r.pixel_scale = or_default(f.pixel_scale(), 0.2);
  r.psf_fwhm = or_default(f.psf_fwhm(), 0.8);
  r.psf_beta = or_default(f.psf_beta(), 2.5);
  r.noise_sigma = f.has_noise_sigma() ? f.noise_sigma() : 0.59574;
  r.noise_image = f.noise_image();
  r.truth = f.truth();
  r.psf_image = f.psf_image();
  r.float64 = f.float64();
  r.threads = in.threads();
  r.max_pixels = env.limits.max_pixels;
  pipeline::validate_simulation_request(r);
  return r;
}

fit::ProfileFitRequest profile_fit_request(const v1::FitProfileRequest& request, const ServiceEnv& env) {
  return proto_convert::from_proto(request, [&env](const std::string& path, std::size_t n) {
    return fit::read_covariance_csv(env.paths.input(path).string(), n);
  });
}

}  // namespace anacal::server
