#pragma once
// The (M200c, c200c) pairs of the paper's Table (z_lens = 0.25), used verbatim as simulation truth
// (docs/design/lensing.md §4.2): the concentrations come from colossus' ishiyama21 with the Msun numbers
// read as Msun/h, which is why they do not follow any single c(M) exactly.
#include <array>
#include <optional>

namespace anacal::lensing {

struct TableHalo {
  double m200c_msun;
  double c200c;
};

inline constexpr std::array<TableHalo, 9> kPaperTable = {{
    {1e14, 4.25}, {2e14, 4.02}, {5e14, 3.88}, {8e14, 3.90}, {8.5e14, 3.92},
    {9e14, 3.92}, {9.5e14, 3.94}, {1e15, 3.95}, {1.1e15, 3.95},
}};

// The Table's concentration for a mass within 1e-9 relative of a Table mass, else nullopt.
inline std::optional<double> paper_table_concentration(double m200c_msun) {
  for (const TableHalo& h : kPaperTable)
    if (m200c_msun > h.m200c_msun * (1 - 1e-9) && m200c_msun < h.m200c_msun * (1 + 1e-9)) return h.c200c;
  return std::nullopt;
}

}  // namespace anacal::lensing
