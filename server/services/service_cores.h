#pragma once
// The core functions the simulation, fit and job services call, behind small interfaces so that
// handler tests can mock them (docs/design/service.md §8). The default implementations are the functions
// `anacal-cli --local` runs (core/pipeline, core/fit, core/cov), so server and CLI agree.
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "anacal/cov/covariance_request.h"
#include "anacal/fit/bias_fit.h"
#include "anacal/fit/fit_request.h"
#include "anacal/pipeline/measure.h"
#include "anacal/pipeline/simulate.h"

namespace anacal::server {

class SimulationCore {
 public:
  virtual ~SimulationCore() = default;
  virtual pipeline::SimulationResult simulate(const pipeline::SimulationRequest& request) = 0;
  virtual std::vector<std::string> write(const pipeline::SimulationResult& result, const pipeline::SimulationPaths& paths) {
    return pipeline::write_simulation(result, paths);
  }
};

class FitCore {
 public:
  virtual ~FitCore() = default;
  virtual fit::FitSummary fit_profile(const fit::ProfileFitRequest& request) = 0;
  virtual cov::CovarianceResult covariance(const cov::CovarianceRequest& request) = 0;
  virtual fit::BiasFitSummary fit_bias(std::span<const double> g_true, std::span<const double> m,
                                       std::span<const double> sigma_m, const std::string& source) = 0;
};

class MeasureCore {
 public:
  virtual ~MeasureCore() = default;
  virtual pipeline::MeasureOutcome measure(const pipeline::MeasureRequest& request) = 0;
};

std::shared_ptr<SimulationCore> default_simulation_core();
std::shared_ptr<FitCore> default_fit_core();
std::shared_ptr<MeasureCore> default_measure_core();

}  // namespace anacal::server
