#pragma once
// Private CFITSIO helpers: an owning fitsfile handle, error text from CFITSIO's status and message
// stack, and the open/create calls that take file names literally.
#include <fitsio.h>

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "anacal/core/error.h"
#include "anacal/io/fits_image.h"
#include "anacal/io/header.h"

namespace anacal::io::detail {

// "CFITSIO status N: text; stack: ..."; also clears CFITSIO's error stack.
// Leading and trailing blanks removed (FITS card text).
std::string trim(std::string s);

std::string cfitsio_error_text(int status);

// Throws core::Error(code, "<path>: <what> (<CFITSIO text>)").
[[noreturn]] void fail_fits(core::ErrorCode code, const std::string& path, const std::string& what,
                            int status);
inline void check_fits(int status, core::ErrorCode code, const std::string& path, const std::string& what) {
  if (status != 0) fail_fits(code, path, what, status);
}

class FitsFile {
 public:
  // Opens an existing file read-only. Names are literal: CFITSIO's extended syntax ("!", "[...]",
  // "file://") is not interpreted, so any plain path works. Missing, unreadable, empty and
  // non-FITS files fail with kNotFound / kPermissionDenied / kDataLoss naming the path.
  static FitsFile open_read(const std::string& path);
  // Creates a new file (which must not exist), literal name.
  static FitsFile create(const std::string& path);

  FitsFile(FitsFile&& other) noexcept : f_(other.f_), path_(std::move(other.path_)), size_(other.size_) {
    other.f_ = nullptr;
  }
  FitsFile(const FitsFile&) = delete;
  FitsFile& operator=(const FitsFile&) = delete;
  FitsFile& operator=(FitsFile&&) = delete;
  ~FitsFile();

  fitsfile* get() const { return f_; }
  const std::string& path() const { return path_; }
  std::int64_t file_size() const { return size_; }  // at open time; 0 for created files
  // Flushes and closes, throwing kDataLoss / kInternal on failure (the destructor cannot report).
  void close();

 private:
  FitsFile(fitsfile* f, std::string path, std::int64_t size) : f_(f), path_(std::move(path)), size_(size) {}
  fitsfile* f_ = nullptr;
  std::string path_;
  std::int64_t size_ = 0;
};

// The keywords of the current HDU except structural ones (see is_structural_key).
Header read_current_header(fitsfile* f, const std::string& path);
bool is_structural_key(const std::string& key);

// Writes the cards of `header` (standard cards added by the caller) into the current HDU.
// Structural keys are rejected with kInvalidArgument naming the key.
void write_header_cards(fitsfile* f, const Header& header, const std::string& path);

// Header with the standard cards first, then the caller's cards (standard keys keep the
// standard, current values).
Header with_standard_cards(const Header& user);

// Summary of one HDU found while walking a file.
struct HduInfo {
  int index = 0;  // 0-based
  int type = IMAGE_HDU;
  std::string extname;
  int naxis = 0;
  std::int64_t naxes[9] = {0};
  int bitpix = 0;
  std::string describe() const;  // "HDU 1 'SCI': 3-D image 10x10x3"
};

// Reads the summary of the current HDU.
HduInfo current_hdu_info(fitsfile* f, const std::string& path, int index);

// Bytes the current HDU's data need (from the raw BITPIX/NAXISn/PCOUNT/GCOUNT cards), so a
// truncated file is caught before reading rather than relying on a read error.
void check_data_present(fitsfile* f, const std::string& path, std::int64_t file_size, const std::string& what);

// Moves to HDU `index` (0-based). Returns false if the file has fewer HDUs (the end of the file
// was reached cleanly); throws kDataLoss if a header is corrupt or truncated.
bool move_to_hdu(fitsfile* f, const std::string& path, std::int64_t file_size, int index);

// Walks the HDUs from 0 until `visit` returns true (the file is left at that HDU, whose info is
// returned) or the file ends (nullopt). Every visited HDU is appended to `seen` if given.
std::optional<HduInfo> find_hdu(const FitsFile& file, const std::function<bool(const HduInfo&)>& visit,
                                std::vector<HduInfo>* seen = nullptr);
// EXTNAME equal ignoring case and blanks; "PRIMARY" also names HDU 0 without an EXTNAME.
bool extname_matches(const HduInfo& info, const std::string& name);
// "HDU 0: no data (NAXIS=0); HDU 1 'CATALOG': binary table".
std::string describe_all(const std::vector<HduInfo>& hdus);

// For a selector by index or EXTNAME: moves to that HDU and returns it, or fails with kNotFound
// (kInvalidArgument for a negative index) naming the file and the HDUs it has. For
// HduSelector::first_image() it returns nullopt: each reader has its own default.
std::optional<HduInfo> find_selected_hdu(const FitsFile& file, const HduSelector& sel, std::vector<HduInfo>* seen);

// For a tile-compressed image HDU (a no-op otherwise): checks the binary table against the tiled
// image convention before CFITSIO decodes anything (CFITSIO trusts it and overwrites memory on
// mutated files). Refuses HCOMPRESS_1 and PLIO_1, whose decoders cannot be made safe from
// outside. With `check_streams`, also decodes every RICE_1 tile once into scratch memory to prove
// its stream stays within its bytes, and inflates every GZIP tile into a bounded buffer.
// kInvalidArgument / kDataLoss name the file, `what` and the problem.
void check_compressed_image(fitsfile* f, const std::string& path, const std::string& what, bool check_streams);

// Before CFITSIO opens an HDU, checks in `cards` (its raw header) what CFITSIO 4.2.0 parses
// unsafely while opening it: a table's mandatory cards (TFIELDS may be used unset or above
// 999) and, for a
// tile-compressed image, its keywords (it divides by ZTILEn and the Rice block size).
void check_raw_header(const std::vector<std::string>& cards, const std::string& path, const std::string& what);

// The 80-character cards of the header starting at byte `offset` of `path`, up to END or else
// the end of the file.
std::vector<std::string> read_raw_header(const std::string& path, std::int64_t offset, std::int64_t file_size);

// BSCALE and BZERO of the current HDU, when present, must be finite and BSCALE non-zero
// (kInvalidArgument naming the file and `what`).
void check_scaling(fitsfile* f, const std::string& path, const std::string& what);

}  // namespace anacal::io::detail
