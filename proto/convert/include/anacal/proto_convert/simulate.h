#pragma once
// anacal.v1 SimulateFieldRequest <-> pipeline::SimulationRequest, both directions in one place (the
// CLI sends what the daemon reads): from_proto(to_proto(r)) == r field for field. An unset proto
// field means the request's documented default; an unknown enum value is kInvalidArgument naming
// the field. Limits (max_pixels) and validation are the caller's.
#include <functional>
#include <string>

#include "anacal/pipeline/simulate.h"
#include "anacal/v1/simulate.pb.h"

namespace anacal::proto_convert {

v1::SimulateFieldRequest to_proto(const pipeline::SimulationRequest& request);

// Resolves the population catalogue's ImageSource to a path (the server confines it).
using CatalogPathResolver = std::function<std::string(const v1::ImageSource& source, const std::string& field)>;
// A population catalogue needs `resolve_catalog` (kUnimplemented without one).
pipeline::SimulationRequest from_proto(const v1::SimulateFieldRequest& request,
                                       const CatalogPathResolver& resolve_catalog = {});

}  // namespace anacal::proto_convert
