#include "anacal/proto_convert/simulate.h"

#include <filesystem>

#include "anacal/core/error.h"
#include "anacal/proto_convert/field_rules.h"

namespace anacal::proto_convert {

using core::ErrorCode;

v1::SimulateFieldRequest to_proto(const pipeline::SimulationRequest& r) {
  v1::SimulateFieldRequest q;
  auto* f = q.mutable_field();
  f->set_size(r.size);
  f->set_seed(r.seed);
  f->set_rotation(r.rotation);
  f->set_twin(r.twin == "shape" ? v1::TWIN_SHAPE : v1::TWIN_SCENE);
  f->set_shear_sign(r.shear_sign);
  f->set_layout(r.layout == "grid"          ? v1::LAYOUT_GRID
                : r.layout == "hex"         ? v1::LAYOUT_HEX
                : r.layout == "random_disk" ? v1::LAYOUT_RANDOM_DISK
                                            : v1::LAYOUT_RANDOM);
  f->set_population(r.population == "fixed"     ? v1::POPULATION_FIXED
                    : r.population == "catalog" ? v1::POPULATION_CATALOG
                                                : v1::POPULATION_CATSIM);
  // The server reads the catalogue from its own file system (shared storage, allowed roots).
  if (r.population == "catalog") f->mutable_catalog()->set_server_path(std::filesystem::absolute(r.catalog_path).string());
  f->set_fixed_morphology(r.fixed_morphology == "dev" ? v1::MORPHOLOGY_DEVAUCOULEURS
                          : r.fixed_morphology == "bd" ? v1::MORPHOLOGY_BULGE_DISK
                                                       : v1::MORPHOLOGY_EXPONENTIAL);
  f->set_fixed_hlr(r.fixed_hlr);
  f->set_fixed_mag(r.fixed_mag);
  f->set_density(r.density);
  f->set_spacing(r.spacing);
  f->set_pixel_centres(r.pixel_centres);
  f->set_pixel_scale(r.pixel_scale);
  f->set_psf_fwhm(r.psf_fwhm);
  f->set_psf_beta(r.psf_beta);
  f->set_noise_sigma(r.noise_sigma);
  f->set_noise_image(r.noise_image);
  f->set_truth(r.truth);
  f->set_psf_image(r.psf_image);
  f->set_float64(r.float64);
  f->set_render_fft(r.render_fft == "compact" ? v1::RENDER_FFT_COMPACT : v1::RENDER_FFT_GALSIM);
  f->set_noise_generator(r.noise_generator == "boxmuller" ? v1::NOISE_GENERATOR_BOXMULLER : v1::NOISE_GENERATOR_POLAR);
  f->mutable_center()->set_ra(r.center_ra);
  f->mutable_center()->set_dec(r.center_dec);
  if (r.kind == pipeline::SimulationKind::kCluster) {
    auto* c = q.mutable_cluster();
    c->set_mass(r.mass);
    c->set_concentration(r.concentration);
    c->set_z_lens(r.z_lens);
    c->set_z_source(r.z_source);
    c->set_lens_mode(r.lens_mode == "xlens"            ? v1::LENS_MODE_XLENS
                     : r.lens_mode == "no-kappa"       ? v1::LENS_MODE_NO_KAPPA
                     : r.lens_mode == "xlens-no-kappa" ? v1::LENS_MODE_XLENS_NO_KAPPA
                                                       : v1::LENS_MODE_EXACT);
    c->set_halo_x(r.halo_x);
    c->set_halo_y(r.halo_y);
  } else {
    auto* s = q.mutable_constant_shear();
    s->set_g(r.g);
    s->set_component(r.component);
    s->set_sign(r.sign);
    s->set_kappa(r.kappa);
  }
  q.mutable_output()->set_format(v1::OUTPUT_FORMAT_FITS);
  q.set_threads(r.threads);
  return q;
}

pipeline::SimulationRequest from_proto(const v1::SimulateFieldRequest& in, const CatalogPathResolver& resolve_catalog) {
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
  if (f.has_center()) {
    r.center_ra = f.center().ra();
    r.center_dec = f.center().dec();
  }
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
      if (!resolve_catalog) core::fail(ErrorCode::kUnimplemented, "field.catalog: not accepted here");
      r.catalog_path = resolve_catalog(f.catalog(), "field.catalog");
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
  switch (f.render_fft()) {
    case v1::RENDER_FFT_UNSPECIFIED:
    case v1::RENDER_FFT_GALSIM: r.render_fft = "galsim"; break;
    case v1::RENDER_FFT_COMPACT: r.render_fft = "compact"; break;
    default: bad_field("field.render_fft: unknown value " + std::to_string(f.render_fft()));
  }
  switch (f.noise_generator()) {
    case v1::NOISE_GENERATOR_UNSPECIFIED:
    case v1::NOISE_GENERATOR_POLAR: r.noise_generator = "polar"; break;
    case v1::NOISE_GENERATOR_BOXMULLER: r.noise_generator = "boxmuller"; break;
    default: bad_field("field.noise_generator: unknown value " + std::to_string(f.noise_generator()));
  }
  r.threads = in.threads();
  return r;
}

}  // namespace anacal::proto_convert
