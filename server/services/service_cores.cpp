#include "service_cores.h"

namespace anacal::server {
namespace {

class PipelineSimulation final : public SimulationCore {
 public:
  pipeline::SimulationResult simulate(const pipeline::SimulationRequest& r) override { return pipeline::simulate_field(r); }
};

class CoreFit final : public FitCore {
 public:
  fit::FitSummary fit_profile(const fit::ProfileFitRequest& r) override { return fit::run_profile_fit(r); }
  cov::CovarianceResult covariance(const cov::CovarianceRequest& r) override { return cov::run_covariance(r); }
  fit::BiasFitSummary fit_bias(std::span<const double> g, std::span<const double> m, std::span<const double> s,
                               const std::string& source) override {
    return fit::fit_shear_bias(g, m, s, source);
  }
};

class PipelineMeasure final : public MeasureCore {
 public:
  pipeline::MeasureOutcome measure(const pipeline::MeasureRequest& r) override { return pipeline::measure_image(r); }
};

}  // namespace

std::shared_ptr<SimulationCore> default_simulation_core() { return std::make_shared<PipelineSimulation>(); }
std::shared_ptr<FitCore> default_fit_core() { return std::make_shared<CoreFit>(); }
std::shared_ptr<MeasureCore> default_measure_core() { return std::make_shared<PipelineMeasure>(); }

}  // namespace anacal::server
