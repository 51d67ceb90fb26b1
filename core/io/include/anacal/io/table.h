#pragma once
// Catalogues: typed columns with units, written as FITS BINTABLE (default, EXTNAME = CATALOG)
// or ECSV, and read back from either (read_catalogue tells them apart).
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "anacal/io/fits_image.h"
#include "anacal/io/header.h"

namespace anacal::io {

using ColumnData = std::variant<std::vector<double>, std::vector<float>, std::vector<std::int32_t>,
                                std::vector<std::int64_t>, std::vector<bool>>;

struct Column {
  std::string name;
  std::string unit;         // FITS TUNIT / ECSV unit; empty = dimensionless
  std::string description;  // TTYPE comment / ECSV description
  ColumnData data;
  std::size_t size() const;
};

class Table {
 public:
  // All columns must have the same length (kInvalidArgument naming the column otherwise);
  // duplicate names are an error too.
  Column& add(std::string name, ColumnData data, std::string unit = {}, std::string description = {});
  std::size_t num_rows() const;
  const Column* find(std::string_view name) const;
  const Column& at(std::string_view name) const;  // kInvalidArgument "no column 'x'" if absent
  // A numeric column converted to double (bool -> 0/1).
  std::vector<double> as_double(std::string_view name) const;

  std::vector<Column>& columns() { return columns_; }
  const std::vector<Column>& columns() const { return columns_; }
  Header& header() { return header_; }
  const Header& header() const { return header_; }

 private:
  std::vector<Column> columns_;
  Header header_;
};

struct TableWriteOptions {
  bool overwrite = false;
  std::string extname = "CATALOG";
};

// Empty primary HDU + one BINTABLE; TUNIT per column; the standard cards and the table's header
// cards; CHECKSUM/DATASUM on both HDUs. Passes fitsverify and reads with astropy (units kept).
void write_fits_table(const std::string& path, const Table& table, const TableWriteOptions& options = {});
// The bytes write_fits_table() writes, built in memory (a CFITSIO memory file) for a catalogue
// streamed to a client; `name` names the catalogue in errors.
std::string fits_table_bytes(const Table& table, const TableWriteOptions& options = {},
                             const std::string& name = "catalogue");

// Reads a BINTABLE (default: the HDU named CATALOG, else the first table HDU) with its header.
Table read_fits_table(const std::string& path, const HduSelector& hdu = HduSelector::first_image());

// ECSV 1.0 (astropy's format): YAML header with names, units, dtypes, descriptions and the header
// cards as meta; doubles with 17 significant digits. `path` = "-" writes to stdout.
void write_ecsv(const std::string& path, const Table& table, bool overwrite = false);
// The text write_ecsv() writes, in memory; `name` names the catalogue in errors.
std::string ecsv_bytes(const Table& table, const std::string& name = "catalogue");

// Reads an ECSV table: numeric and bool columns (float64, float32, integers, bool) with their
// units and descriptions, the `meta` entries as header cards (quoted = string; integers, floats,
// booleans typed as FITS would) and HISTORY/COMMENT lists. Space or comma delimiter; string,
// multidimensional columns and masked integers are refused (kInvalidArgument naming the file, line,
// column); a masked float ("", as astropy writes NaN of a masked column) reads as NaN.
Table read_ecsv(const std::string& path);

enum class CatalogueFormat { kFits, kEcsv };
// From the first bytes: FITS ('SIMPLE  =', or gzip, which CFITSIO opens) or ECSV ('# %ECSV').
// kInvalidArgument naming both formats for anything else; kNotFound for a missing file.
CatalogueFormat catalogue_format(const std::string& path);
// The one reader for catalogues every command takes (shear, profile, fit catalog, the server's
// calls): read_fits_table (HDU CATALOG, else the first table) or read_ecsv.
Table read_catalogue(const std::string& path);
// The catalogue's header cards (FITS: HDU 1, where measure writes its table; ECSV: the meta).
Header read_catalogue_header(const std::string& path);

}  // namespace anacal::io
