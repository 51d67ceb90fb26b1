#pragma once
// Galaxy catalogues for `simulate catalog`: one GalaxySpec per row, from CSV or a FITS table.
//
// Columns (names case-insensitive): x, y (required: 0-based pixel of the lensed centroid),
// flux_disk, hlr_disk, e1_disk, e2_disk, flux_bulge, hlr_bulge, e1_bulge, e2_bulge, flux_point,
// g1, g2, mu. Missing optional columns default to 0 (mu to 1). Other columns are ignored and
// listed in `ignored_columns` (so a truth catalogue with many more columns reads as it is). A
// column named `drawn` (the simulations' truth catalogues) is a row filter: rows with drawn = 0
// (sources dropped by the lensing or outside the field) are skipped without validation.
//
// CSV: comma-separated, the first non-comment line is the header, lines starting with '#' and
// blank lines are skipped, every row has as many fields as the header, every field is a number
// (std::from_chars syntax, surrounding spaces allowed). FITS: a BINTABLE read with
// io::read_fits_table (the HDU named CATALOG, else the first table), numeric columns.
//
// Every error is kInvalidArgument (kNotFound for a missing file, kDataLoss for unreadable FITS)
// naming the file, the line or row, the column and the rule: missing x or y, duplicate columns,
// empty or non-numeric fields, wrong field counts, and each rule of validate() (non-finite
// values, negative flux or hlr, flux > 0 with hlr = 0, |e| >= 1, |g| >= 1, mu <= 0).
#include <string>
#include <string_view>
#include <vector>

#include "anacal/render/galaxy.h"

namespace anacal::render {

struct GalaxyCatalog {
  std::vector<GalaxySpec> galaxies;
  std::vector<std::string> ignored_columns;  // in the file, not used (as spelled there)
  std::vector<std::string> defaulted_columns;  // optional columns absent from the file
  std::string format;                          // "csv" or "fits"
  std::size_t skipped_undrawn = 0;             // rows with drawn = 0
};

// The column names, in catalogue order.
const std::vector<std::string>& galaxy_catalog_columns();

// FITS if the name ends in .fits/.fit/.fts (optionally .gz) or the file starts with "SIMPLE  =",
// CSV otherwise.
GalaxyCatalog read_galaxy_catalog(const std::string& path);

// The CSV parser on text; `name` is used in messages.
GalaxyCatalog parse_galaxy_csv(std::string_view text, const std::string& name);

}  // namespace anacal::render
