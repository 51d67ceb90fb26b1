#include "anacal/halo/concentration_relation.h"

#include <cmath>
#include <sstream>
#include <string>

#include "anacal/core/number_text.h"
#include "anacal/core/error.h"
#include "anacal/halo/concentration.h"
#include "anacal/lensing/paper_table.h"

namespace anacal::halo {
namespace {

const HaloCosmology& colossus_planck18() {
  static const HaloCosmology cosmology(HaloCosmologyParams::colossus_planck18());
  return cosmology;
}

double table_relation(double m) {
  const auto& t = lensing::kPaperTable;
  if (m <= t.front().m200c_msun) return t.front().c200c;
  if (m >= t.back().m200c_msun) return t.back().c200c;
  std::size_t i = 0;
  while (m > t[i + 1].m200c_msun) ++i;
  const double f = std::log(m / t[i].m200c_msun) / std::log(t[i + 1].m200c_msun / t[i].m200c_msun);
  return t[i].c200c + f * (t[i + 1].c200c - t[i].c200c);
}

}  // namespace

ConcentrationRelation parse_concentration_relation(std::string_view name) {
  if (name == "table") return ConcentrationRelation::kTable;
  if (name == "ishiyama21" || name == "ishiyama21-as-given") return ConcentrationRelation::kIshiyama21AsGiven;
  if (name == "ishiyama21-physical") return ConcentrationRelation::kIshiyama21;
  core::fail(core::ErrorCode::kInvalidArgument, "concentration relation '" + std::string(name) +
                                                    "': expected table, ishiyama21 or ishiyama21-physical");
}

std::string_view to_string(ConcentrationRelation relation) {
  switch (relation) {
    case ConcentrationRelation::kTable: return "table";
    case ConcentrationRelation::kIshiyama21AsGiven: return "ishiyama21";
    case ConcentrationRelation::kIshiyama21: return "ishiyama21-physical";
  }
  return "?";
}

double concentration_relation(double m200c_msun, double z, ConcentrationRelation which) {
  if (!std::isfinite(m200c_msun) || m200c_msun <= 0) {
    std::ostringstream msg;
    msg << "concentration relation: M200c must be finite and > 0 Msun (got " << core::format_shortest(m200c_msun) << ")";
    core::fail(core::ErrorCode::kInvalidArgument, msg.str());
  }
  if (!std::isfinite(z) || z < 0) {
    std::ostringstream msg;
    msg << "concentration relation: z must be finite and >= 0 (got " << core::format_shortest(z) << ")";
    core::fail(core::ErrorCode::kInvalidArgument, msg.str());
  }
  switch (which) {
    case ConcentrationRelation::kTable:
      if (std::abs(z - 0.25) > 1e-9) {
        std::ostringstream msg;
        msg << "concentration relation 'table': the paper's Table is for z = 0.25 (got z = " << z
            << "); use ishiyama21 at other redshifts";
        core::fail(core::ErrorCode::kInvalidArgument, msg.str());
      }
      return table_relation(m200c_msun);
    case ConcentrationRelation::kIshiyama21AsGiven:
      return ishiyama21_concentration(colossus_planck18(), m200c_msun, z, MassDefinition::k200c);
    case ConcentrationRelation::kIshiyama21:
      return ishiyama21_concentration(colossus_planck18(), m200c_msun * colossus_planck18().h(), z,
                                      MassDefinition::k200c);
  }
  core::fail(core::ErrorCode::kInvalidArgument, "unknown concentration relation");
}

}  // namespace anacal::halo
