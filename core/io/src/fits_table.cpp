// FITS BINTABLE catalogues.
#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <memory>

#include "anacal/core/error.h"
#include "anacal/io/atomic_file.h"
#include "anacal/io/table.h"
#include "fits_handle.h"
#include "table_util.h"

namespace anacal::io {
namespace {

using core::ErrorCode;
using detail::FitsFile;
using detail::HduInfo;

struct ColumnFormat {
  const char* tform;
  int datatype;
};

ColumnFormat format_of(const ColumnData& data) {
  switch (data.index()) {
    case 0: return {"1D", TDOUBLE};
    case 1: return {"1E", TFLOAT};
    case 2: return {"1J", TINT};
    case 3: return {"1K", TLONGLONG};
    default: return {"1L", TLOGICAL};
  }
}

bool is_table(const HduInfo& h) { return h.type == BINARY_TBL || h.type == ASCII_TBL; }

std::string read_key_string(fitsfile* f, const std::string& key, std::string* comment) {
  char value[FLEN_VALUE] = {0};
  char com[FLEN_COMMENT] = {0};
  int status = 0;
  if (fits_read_key(f, TSTRING, key.c_str(), value, com, &status) != 0) {
    fits_clear_errmsg();
    return {};
  }
  if (comment) *comment = com;
  return value;
}

// A string keyword with CONTINUE cards; "" if absent.
std::string read_long_string(fitsfile* f, const std::string& key) {
  char* value = nullptr;
  int status = 0;
  if (fits_read_key_longstr(f, key.c_str(), &value, nullptr, &status) != 0) {
    fits_clear_errmsg();
    return {};
  }
  std::string out = value ? value : "";
  if (value) fits_free_memory(value, &status);
  return out;
}

// Which C++ column type a FITS column (after TSCAL/TZERO) is read into; -1 if unsupported.
int column_kind(int typecode) {
  switch (typecode) {
    case TDOUBLE: return 0;
    case TFLOAT: return 1;
    case TBYTE: case TSBYTE: case TSHORT: case TUSHORT: case TINT: case TLONG: return 2;
    case TUINT: case TULONG: case TLONGLONG: return 3;
    case TLOGICAL: return 4;
    default: return -1;
  }
}

}  // namespace

namespace {

void check_writable(const std::string& path, const Table& table, const TableWriteOptions& options) {
  detail::validate_for_writing(table, path);
  if (options.extname.empty()) core::fail(ErrorCode::kInvalidArgument, path + ": empty EXTNAME for the table");
}

// The primary HDU and the BINTABLE into a new, empty file (on disk or in memory); `path` names it
// in errors.
void write_table_hdus(fitsfile* f, const std::string& path, const Table& table, const TableWriteOptions& options) {
  const Header primary_cards = detail::with_standard_cards(Header{});
  const Header table_cards = detail::with_standard_cards(table.header());
  const auto& cols = table.columns();
  const auto nrows = static_cast<LONGLONG>(table.num_rows());
  {
    int status = 0;
    fits_create_img(f, BYTE_IMG, 0, nullptr, &status);
    detail::check_fits(status, ErrorCode::kInternal, path, "cannot create the primary HDU");
    detail::write_header_cards(f, primary_cards, path);
    fits_write_chksum(f, &status);

    std::vector<std::string> names, forms, units;
    for (const auto& c : cols) {
      names.push_back(c.name);
      forms.push_back(format_of(c.data).tform);
      units.push_back(c.unit);
    }
    std::vector<char*> ttype, tform, tunit;
    for (std::size_t i = 0; i < cols.size(); ++i) {
      ttype.push_back(names[i].data());
      tform.push_back(forms[i].data());
      tunit.push_back(units[i].data());
    }
    // Sized up front so CFITSIO does not grow the table while we write.
    fits_create_tbl(f, BINARY_TBL, nrows, static_cast<int>(cols.size()), ttype.data(), tform.data(),
                    tunit.data(), options.extname.c_str(), &status);
    detail::check_fits(status, ErrorCode::kInvalidArgument, path, "cannot create the BINTABLE");
    // The description as the TTYPE comment (fitsverify, CFITSIO tools) and as TCOMMn, the card
    // astropy and fitsio show (long descriptions continue with CONTINUE cards).
    for (std::size_t i = 0; i < cols.size(); ++i) {
      if (cols[i].description.empty()) continue;
      const std::string n = std::to_string(i + 1);
      fits_modify_comment(f, ("TTYPE" + n).c_str(), cols[i].description.c_str(), &status);
      std::string text = cols[i].description;
      const std::string key = "TCOMM" + n, comment = "description of column " + n;
      fits_write_key_longstr(f, key.c_str(), text.data(), comment.c_str(), &status);
    }
    detail::check_fits(status, ErrorCode::kInvalidArgument, path, "cannot write column descriptions");
    detail::write_header_cards(f, table_cards, path);

    // Row blocks of CFITSIO's optimal size: all columns of a block stay in its buffers.
    long block = 0;
    fits_get_rowsize(f, &block, &status);
    block = std::max(block, 1L);
    std::vector<char> logical;
    for (LONGLONG first = 0; first < nrows; first += block) {
      const LONGLONG n = std::min<LONGLONG>(block, nrows - first);
      for (std::size_t i = 0; i < cols.size(); ++i) {
        const int colnum = static_cast<int>(i) + 1;
        const int datatype = format_of(cols[i].data).datatype;
        if (const auto* b = std::get_if<std::vector<bool>>(&cols[i].data)) {
          logical.resize(static_cast<std::size_t>(n));
          for (LONGLONG k = 0; k < n; ++k) logical[static_cast<std::size_t>(k)] = (*b)[first + k] ? 1 : 0;
          fits_write_col(f, TLOGICAL, colnum, first + 1, 1, n, logical.data(), &status);
        } else {
          std::visit(
              [&](const auto& v) {
                using T = typename std::decay_t<decltype(v)>::value_type;
                if constexpr (!std::is_same_v<T, bool>)
                  fits_write_col(f, datatype, colnum, first + 1, 1, n, const_cast<T*>(v.data() + first), &status);
              },
              cols[i].data);
        }
        detail::check_fits(status, ErrorCode::kInternal, path, "cannot write column '" + cols[i].name + "'");
      }
    }
    fits_write_chksum(f, &status);
    detail::check_fits(status, ErrorCode::kInternal, path, "cannot write CHECKSUM/DATASUM");
  }
}

void free_memfile(void* p) { std::free(p); }

}  // namespace

void write_fits_table(const std::string& path, const Table& table, const TableWriteOptions& options) {
  check_writable(path, table, options);
  AtomicOutput out(path, options.overwrite);
  {
    FitsFile file = FitsFile::create(out.temp_path());
    write_table_hdus(file.get(), path, table, options);
    file.close();
  }
  out.commit();
}

std::string fits_table_bytes(const Table& table, const TableWriteOptions& options, const std::string& name) {
  check_writable(name, table, options);
  // A CFITSIO memory file grown with realloc; the buffer stays ours after fits_close_file. Its
  // growth step is the table's data and a generous header, so a large catalogue is allocated
  // once rather than grown (and copied) step by step.
  std::size_t row_bytes = 0;
  for (const auto& c : table.columns()) row_bytes += c.data.index() == 0 || c.data.index() == 3 ? 8 : c.data.index() == 4 ? 1 : 4;
  const std::size_t growth = std::max<std::size_t>(2880 * 64, table.num_rows() * row_bytes + 2880 * 32);
  void* buffer = nullptr;
  std::size_t buffer_size = 0;
  std::unique_ptr<void, void (*)(void*)> owned(nullptr, free_memfile);
  LONGLONG file_end = 0;
  {
    fitsfile* f = nullptr;
    int status = 0;
    fits_create_memfile(&f, &buffer, &buffer_size, growth, std::realloc, &status);
    if (status != 0) detail::fail_fits(ErrorCode::kResourceExhausted, name, "cannot create a FITS memory file", status);
    struct Close {
      fitsfile* f;
      void* const& buffer;
      std::unique_ptr<void, void (*)(void*)>& owned;
      ~Close() {
        int s = 0;
        fits_close_file(f, &s);
        fits_clear_errmsg();
        owned.reset(buffer);  // realloc may have moved it while writing
      }
    } close{f, buffer, owned};
    write_table_hdus(f, name, table, options);
    // The file ends where the last HDU's data (padded to 2880-byte blocks) end; the buffer may be larger.
    LONGLONG head = 0, data = 0;
    fits_flush_file(f, &status);
    fits_get_hduaddrll(f, &head, &data, &file_end, &status);
    detail::check_fits(status, ErrorCode::kInternal, name, "cannot finish the FITS memory file");
  }
  return std::string(static_cast<const char*>(owned.get()), static_cast<std::size_t>(file_end));
}

Table read_fits_table(const std::string& path, const HduSelector& hdu) {
  FitsFile file = FitsFile::open_read(path);
  std::vector<HduInfo> seen;
  std::optional<HduInfo> found = detail::find_selected_hdu(file, hdu, &seen);
  if (hdu.is_first_image()) {
    // Default: the HDU named CATALOG, else the first table.
    found = detail::find_hdu(file, [&](const HduInfo& h) { return is_table(h) && detail::extname_matches(h, "CATALOG"); },
                             &seen);
    if (!found) {
      const auto first = std::find_if(seen.begin(), seen.end(), is_table);
      if (first == seen.end())
        core::fail(ErrorCode::kFailedPrecondition, path + ": no table HDU (found: " + detail::describe_all(seen) + ")");
      detail::move_to_hdu(file.get(), path, file.file_size(), first->index);
      found = *first;
    }
  }
  if (!is_table(*found))
    core::fail(ErrorCode::kFailedPrecondition,
               path + ": " + hdu.describe() + " is not a table [" + found->describe() + "]");
  fitsfile* f = file.get();
  const std::string what = "HDU " + std::to_string(found->index);
  detail::check_data_present(f, path, file.file_size(), what);

  int status = 0, ncols = 0;
  LONGLONG nrows = 0;
  fits_get_num_cols(f, &ncols, &status);
  fits_get_num_rowsll(f, &nrows, &status);
  detail::check_fits(status, ErrorCode::kDataLoss, path, "cannot read the table size of " + what);
  long block = 0;
  fits_get_rowsize(f, &block, &status);
  block = std::max(block, 1L);

  Table table;
  for (int col = 1; col <= ncols; ++col) {
    std::string comment;
    const std::string name = read_key_string(f, "TTYPE" + std::to_string(col), &comment);
    if (comment.rfind("label for field", 0) == 0) comment.clear();  // CFITSIO's default comment
    if (const std::string tcomm = read_long_string(f, "TCOMM" + std::to_string(col)); !tcomm.empty()) comment = tcomm;
    const std::string colname = name.empty() ? "col" + std::to_string(col) : name;
    const std::string unit = read_key_string(f, "TUNIT" + std::to_string(col), nullptr);
    int typecode = 0;
    LONGLONG repeat = 0, width = 0;
    fits_get_eqcoltypell(f, col, &typecode, &repeat, &width, &status);
    detail::check_fits(status, ErrorCode::kDataLoss, path, "cannot read the type of column '" + colname + "'");
    const int kind = column_kind(typecode);
    if (kind < 0 || repeat < 1)
      core::fail(ErrorCode::kFailedPrecondition,
                 path + ": column '" + colname + "' has an unsupported type (TFORM" + std::to_string(col) + " = '" +
                     read_key_string(f, "TFORM" + std::to_string(col), nullptr) +
                     "'; supported: numeric and logical scalars or fixed-length vectors)");
    // Vector columns are flattened into name_0, name_1, ... (as in the ECSV output).
    const auto nrep = static_cast<std::size_t>(repeat);
    auto read_as = [&](auto tag, int datatype) {
      using T = decltype(tag);
      std::vector<std::vector<T>> parts(nrep, std::vector<T>(static_cast<std::size_t>(nrows)));
      std::vector<std::conditional_t<std::is_same_v<T, bool>, char, T>> buf;
      for (LONGLONG first = 0; first < nrows; first += block) {
        const LONGLONG n = std::min<LONGLONG>(block, nrows - first);
        buf.resize(static_cast<std::size_t>(n) * nrep);
        int anynul = 0;
        fits_read_col(f, datatype, col, first + 1, 1, n * repeat, nullptr, buf.data(), &anynul, &status);
        detail::check_fits(status, ErrorCode::kDataLoss, path, "cannot read column '" + colname + "' of " + what);
        for (LONGLONG r = 0; r < n; ++r)
          for (std::size_t e = 0; e < nrep; ++e)
            parts[e][static_cast<std::size_t>(first + r)] = static_cast<T>(buf[static_cast<std::size_t>(r) * nrep + e]);
      }
      for (std::size_t e = 0; e < nrep; ++e)
        table.add(nrep == 1 ? colname : colname + "_" + std::to_string(e), std::move(parts[e]), unit, comment);
    };
    switch (kind) {
      case 0: read_as(double{}, TDOUBLE); break;
      case 1: read_as(float{}, TFLOAT); break;
      case 2: read_as(std::int32_t{}, TINT); break;
      case 3: read_as(std::int64_t{}, TLONGLONG); break;
      default: read_as(bool{}, TLOGICAL); break;
    }
  }
  table.header() = detail::read_current_header(f, path);
  file.close();
  return table;
}

}  // namespace anacal::io
