#pragma once
// c200c(M200c) for fits that tie the concentration to the mass (`--concentration relation`).
// Small and stable on purpose: the fit calls only this.
//
//   kTable               the paper's Table pairs (z = 0.25), linear in ln M between them, flat
//                        (end value) outside 1e14..1.1e15 Msun; z must be 0.25.
//   kIshiyama21AsGiven   colossus ishiyama21 (200c, planck18) with the Msun number passed as
//                        Msun/h, the reading that reproduces the Table (docs/design/lensing.md §4.2).
//   kIshiyama21          the same with the mass converted, M·h Msun/h (physically consistent).
#include <string_view>

namespace anacal::halo {

enum class ConcentrationRelation { kTable, kIshiyama21AsGiven, kIshiyama21 };

// "table", "ishiyama21" (as given, the Table's reading) or "ishiyama21-physical";
// kInvalidArgument otherwise.
ConcentrationRelation parse_concentration_relation(std::string_view name);
std::string_view to_string(ConcentrationRelation relation);

// m200c_msun: physical Msun, M200c w.r.t. ρ_crit(z). kInvalidArgument for M <= 0, z < 0,
// non-finite input, or z != 0.25 with kTable. Thread-safe; the ishiyama21 variants reuse one
// colossus-planck18 HaloCosmology.
double concentration_relation(double m200c_msun, double z, ConcentrationRelation which);

}  // namespace anacal::halo
