#include "fits_handle.h"

#include <sys/stat.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>

namespace anacal::io::detail {

std::string trim(std::string s) {
  const auto b = s.find_first_not_of(' ');
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(' ');
  return s.substr(b, e - b + 1);
}

namespace {

using core::ErrorCode;

// FITS string value "'it''s  '" -> "it's" (trailing blanks are not significant).
std::string unquote(const std::string& raw) {
  std::string s = trim(raw);
  if (s.size() < 2 || s.front() != '\'' || s.back() != '\'') return s;
  std::string out;
  for (std::size_t i = 1; i + 1 < s.size(); ++i) {
    out.push_back(s[i]);
    if (s[i] == '\'' && i + 2 < s.size() && s[i + 1] == '\'') ++i;
  }
  const auto e = out.find_last_not_of(' ');
  return e == std::string::npos ? std::string() : out.substr(0, e + 1);
}

bool starts_with_digits_after(const std::string& key, std::string_view prefix) {
  if (key.size() <= prefix.size() || key.compare(0, prefix.size(), prefix) != 0) return false;
  return std::all_of(key.begin() + static_cast<long>(prefix.size()), key.end(),
                     [](char c) { return c >= '0' && c <= '9'; });
}

// The comment block CFITSIO adds with LONGSTRN; not user content, and re-added on write.
constexpr std::array<const char*, 6> kBoilerplateComments = {
    "FITS (Flexible Image Transport System) format is defined in 'Astronomy",
    "and Astrophysics', volume 376, page 359; bibcode: 2001A&A...376..359H",
    "This FITS file may contain long string keyword values that are",
    "continued over multiple keywords.  The HEASARC convention uses the &",
    "character at the end of each substring which is then continued",
    "on the next keyword which has the name CONTINUE.",
};

// Shortest number of significant digits that round-trips `v`, for ffpkyd's negative `decimals`.
int round_trip_digits(double v) {
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::scientific);
  int digits = 0;
  for (char* p = buf; p != res.ptr && *p != 'e'; ++p)
    if (*p >= '0' && *p <= '9') ++digits;
  return std::clamp(digits, 1, 17);
}

bool printable_ascii(const std::string& s) {
  return std::all_of(s.begin(), s.end(), [](char c) { return c >= 32 && c <= 126; });
}

}  // namespace

std::string cfitsio_error_text(int status) {
  char text[FLEN_STATUS] = {0};
  fits_get_errstatus(status, text);
  std::string out = "CFITSIO status " + std::to_string(status) + ": " + text;
  char msg[FLEN_ERRMSG];
  std::string stack;
  while (fits_read_errmsg(msg) != 0) {
    std::string m = trim(msg);
    if (m.empty()) continue;
    if (!stack.empty()) stack += "; ";
    stack += m;
  }
  if (!stack.empty()) out += " [" + stack + "]";
  fits_clear_errmsg();
  return out;
}

void fail_fits(ErrorCode code, const std::string& path, const std::string& what, int status) {
  std::string msg = path + ": " + what;
  if (status != 0) msg += " (" + cfitsio_error_text(status) + ")";
  core::fail(code, msg);
}

FitsFile FitsFile::open_read(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    const int err = errno;
    if (err == EACCES) core::fail(ErrorCode::kPermissionDenied, path + ": permission denied");
    core::fail(ErrorCode::kNotFound, path + ": no such file (" + std::strerror(err) + ")");
  }
  if (S_ISDIR(st.st_mode)) core::fail(ErrorCode::kInvalidArgument, path + ": is a directory, not a FITS file");
  // A FIFO or device could block forever; only regular files are read.
  if (!S_ISREG(st.st_mode)) core::fail(ErrorCode::kInvalidArgument, path + ": not a regular file");
  const std::int64_t size = st.st_size;
  if (size == 0) core::fail(ErrorCode::kDataLoss, path + ": empty file (0 bytes), not a FITS file");

  // Check the signature ourselves: CFITSIO's message for arbitrary bytes is not helpful.
  std::FILE* raw = std::fopen(path.c_str(), "rb");
  if (!raw) {
    const int err = errno;
    if (err == EACCES) core::fail(ErrorCode::kPermissionDenied, path + ": permission denied");
    core::fail(ErrorCode::kNotFound, path + ": cannot open (" + std::strerror(err) + ")");
  }
  char head[10] = {0};
  const std::size_t got = std::fread(head, 1, 9, raw);
  std::fclose(raw);
  if (got < 9 || std::memcmp(head, "SIMPLE  =", 9) != 0)
    core::fail(ErrorCode::kDataLoss, path + ": not a FITS file (does not start with 'SIMPLE  =')");
  if (size < 2880)
    core::fail(ErrorCode::kDataLoss, path + ": truncated FITS file (" + std::to_string(size) +
                                         " bytes; a FITS header block alone is 2880)");

  fitsfile* f = nullptr;
  int status = 0;
  // fits_open_diskfile: the name is taken literally (no extended filename syntax).
  if (fits_open_diskfile(&f, path.c_str(), READONLY, &status) != 0) {
    if (f) {
      int s2 = 0;
      fits_close_file(f, &s2);
    }
    fail_fits(ErrorCode::kDataLoss, path, "corrupt or truncated FITS header", status);
  }
  return FitsFile(f, path, size);
}

FitsFile FitsFile::create(const std::string& path) {
  fitsfile* f = nullptr;
  int status = 0;
  if (fits_create_diskfile(&f, path.c_str(), &status) != 0)
    fail_fits(ErrorCode::kPermissionDenied, path, "cannot create FITS file", status);
  return FitsFile(f, path, 0);
}

FitsFile::~FitsFile() {
  if (f_) {
    int status = 0;
    fits_close_file(f_, &status);
    fits_clear_errmsg();
  }
}

void FitsFile::close() {
  if (!f_) return;
  int status = 0;
  fits_close_file(f_, &status);
  f_ = nullptr;
  check_fits(status, ErrorCode::kDataLoss, path_, "error closing FITS file");
}

bool is_structural_key(const std::string& k) {
  static const char* const kExact[] = {
      "SIMPLE", "BITPIX", "NAXIS",  "EXTEND",   "PCOUNT",  "GCOUNT",  "XTENSION", "BSCALE",
      "BZERO",  "BLANK",  "GROUPS", "CHECKSUM", "DATASUM", "EXTNAME", "TFIELDS",  "THEAP",
      "END",    "LONGSTRN", "CONTINUE",
      // tiled-image compression convention
      "ZIMAGE", "ZSIMPLE", "ZTENSION", "ZBITPIX", "ZNAXIS", "ZCMPTYPE", "ZQUANTIZ", "ZDITHER0",
      "ZEXTEND", "ZPCOUNT", "ZGCOUNT", "ZHECKSUM", "ZDATASUM", "ZBLANK", "ZSCALE", "ZZERO",
      "ZMASKCMP", "ZTHEAP"};
  for (const char* e : kExact)
    if (k == e) return true;
  static const char* const kIndexed[] = {"NAXIS", "TTYPE", "TFORM", "TUNIT", "TCOMM", "TDIM",  "TNULL",
                                         "TSCAL", "TZERO", "TDISP", "TBCOL", "ZNAXIS", "ZTILE",
                                         "ZNAME", "ZVAL"};
  for (const char* p : kIndexed)
    if (starts_with_digits_after(k, p)) return true;
  return false;
}

Header read_current_header(fitsfile* f, const std::string& path) {
  Header header;
  int status = 0, nkeys = 0, more = 0;
  check_fits(fits_get_hdrspace(f, &nkeys, &more, &status), ErrorCode::kDataLoss, path,
             "cannot read header");
  for (int i = 1; i <= nkeys; ++i) {
    char card[FLEN_CARD] = {0};
    check_fits(fits_read_record(f, i, card, &status), ErrorCode::kDataLoss, path, "cannot read header card");
    char name[FLEN_KEYWORD] = {0};
    int namelen = 0;
    int st = 0;
    fits_get_keyname(card, name, &namelen, &st);
    const std::string key = trim(name);
    if (st != 0 || key.empty()) {
      fits_clear_errmsg();
      continue;
    }
    if (key == "COMMENT" || key == "HISTORY") {
      std::string text = std::strlen(card) > 8 ? trim(card + 8) : std::string();
      if (key == "HISTORY") {
        header.add_history(text);
      } else if (std::none_of(kBoilerplateComments.begin(), kBoilerplateComments.end(),
                              [&](const char* b) { return text == b; })) {
        header.add_comment(text);
      }
      continue;
    }
    if (is_structural_key(key)) continue;
    char value[FLEN_VALUE] = {0};
    char comment[FLEN_COMMENT] = {0};
    if (fits_parse_value(card, value, comment, &st) != 0) {
      fits_clear_errmsg();
      continue;  // a card CFITSIO cannot parse carries nothing we could use
    }
    const std::string v = trim(value);
    if (v.empty()) continue;  // keyword without a value
    char dtype = 0;
    if (fits_get_keytype(value, &dtype, &st) != 0) {
      fits_clear_errmsg();
      continue;
    }
    switch (dtype) {
      case 'L':
        header.set(key, HeaderValue(v == "T"), trim(comment));
        break;
      case 'I': {
        errno = 0;
        char* end = nullptr;
        const long long iv = std::strtoll(v.c_str(), &end, 10);
        if (errno == ERANGE) header.set(key, HeaderValue(std::strtod(v.c_str(), nullptr)), trim(comment));
        else header.set(key, HeaderValue(static_cast<std::int64_t>(iv)), trim(comment));
        break;
      }
      case 'F': {
        std::string e = v;
        std::replace(e.begin(), e.end(), 'D', 'E');
        std::replace(e.begin(), e.end(), 'd', 'e');
        header.set(key, HeaderValue(std::strtod(e.c_str(), nullptr)), trim(comment));
        break;
      }
      case 'C': {
        std::string s = unquote(v);
        std::string c = trim(comment);
        if (!s.empty() && s.back() == '&') {  // long-string convention: CONTINUE cards follow
          char* longstr = nullptr;
          char lcomment[FLEN_COMMENT] = {0};
          if (fits_read_key_longstr(f, key.c_str(), &longstr, lcomment, &st) == 0 && longstr) {
            s = longstr;
            c = trim(lcomment);
          } else {
            fits_clear_errmsg();
          }
          if (longstr) {
            int s3 = 0;
            fits_free_memory(longstr, &s3);
          }
        }
        header.set(key, HeaderValue(std::move(s)), c);
        break;
      }
      default:  // complex values: kept as their text
        header.set(key, HeaderValue(v), trim(comment));
    }
  }
  return header;
}

Header with_standard_cards(const Header& user) {
  Header h;
  add_standard_cards(h);
  const Header standard = h;
  for (const auto& card : user.cards())
    if (!standard.contains(card.key)) h.set(card.key, card.value, card.comment);
  for (const auto& t : user.history()) h.add_history(t);
  for (const auto& t : user.comments()) h.add_comment(t);
  return h;
}

void write_header_cards(fitsfile* f, const Header& header, const std::string& path) {
  int status = 0;
  bool long_strings = false;
  for (const auto& card : header.cards()) {
    const std::string& key = card.key;
    const std::string where = "header keyword " + key;
    if (is_structural_key(key))
      core::fail(ErrorCode::kInvalidArgument, path + ": " + where + " is structural and written by the library");
    if (!printable_ascii(key) || !printable_ascii(card.comment))
      core::fail(ErrorCode::kInvalidArgument, path + ": " + where + " has non-ASCII characters");
    const char* comment = card.comment.c_str();
    if (const auto* b = std::get_if<bool>(&card.value)) {
      fits_write_key_log(f, key.c_str(), *b ? 1 : 0, comment, &status);
    } else if (const auto* i = std::get_if<std::int64_t>(&card.value)) {
      fits_write_key_lng(f, key.c_str(), static_cast<LONGLONG>(*i), comment, &status);
    } else if (const auto* d = std::get_if<double>(&card.value)) {
      if (!std::isfinite(*d))
        core::fail(ErrorCode::kInvalidArgument, path + ": " + where + " has a non-finite value");
      fits_write_key_dbl(f, key.c_str(), *d, -round_trip_digits(*d), comment, &status);
    } else {
      const auto& s = std::get<std::string>(card.value);
      if (!printable_ascii(s))
        core::fail(ErrorCode::kInvalidArgument, path + ": " + where + " has a non-ASCII string value");
      if (s.size() > 68) {
        // CFITSIO 4.2 drops the continuation of HIERARCH long strings; refuse rather than truncate.
        if (key.size() > 8)
          core::fail(ErrorCode::kInvalidArgument,
                     path + ": " + where + " is longer than 8 characters and its string value (" +
                         std::to_string(s.size()) + " characters) does not fit one card");
        long_strings = true;
      }
      fits_write_key_longstr(f, key.c_str(), s.c_str(), comment, &status);
    }
    check_fits(status, ErrorCode::kInvalidArgument, path, "cannot write " + where);
  }
  if (long_strings) fits_write_key_longwarn(f, &status);
  for (const auto& t : header.comments()) {
    if (!printable_ascii(t)) core::fail(ErrorCode::kInvalidArgument, path + ": non-ASCII COMMENT text");
    fits_write_comment(f, t.c_str(), &status);
  }
  for (const auto& t : header.history()) {
    if (!printable_ascii(t)) core::fail(ErrorCode::kInvalidArgument, path + ": non-ASCII HISTORY text");
    fits_write_history(f, t.c_str(), &status);
  }
  check_fits(status, ErrorCode::kInvalidArgument, path, "cannot write header");
}

std::string HduInfo::describe() const {
  std::string s = "HDU " + std::to_string(index);
  if (!extname.empty()) s += " '" + extname + "'";
  s += ": ";
  if (type == IMAGE_HDU) {
    if (naxis == 0) return s + "no data (NAXIS=0)";
    s += std::to_string(naxis) + "-D image (NAXIS=" + std::to_string(naxis) + ") ";
    for (int a = 0; a < naxis && a < 9; ++a) {
      if (a) s += 'x';
      s += std::to_string(naxes[a]);
    }
    return s;
  }
  return s + (type == BINARY_TBL ? "binary table" : "ASCII table");
}

HduInfo current_hdu_info(fitsfile* f, const std::string& path, int index) {
  HduInfo info;
  info.index = index;
  int status = 0;
  check_fits(fits_get_hdu_type(f, &info.type, &status), ErrorCode::kDataLoss, path, "cannot read HDU type");
  char extname[FLEN_VALUE] = {0};
  if (fits_read_key(f, TSTRING, "EXTNAME", extname, nullptr, &status) == 0) info.extname = trim(extname);
  status = 0;
  fits_clear_errmsg();
  if (info.type == IMAGE_HDU) {
    LONGLONG naxes[9] = {0};
    check_fits(fits_get_img_paramll(f, 9, &info.bitpix, &info.naxis, naxes, &status), ErrorCode::kDataLoss,
               path, "cannot read image parameters of HDU " + std::to_string(index));
    for (int a = 0; a < 9; ++a) info.naxes[a] = naxes[a];
  } else {
    info.naxis = 2;
    long nrows = 0;
    int ncols = 0;
    fits_get_num_rows(f, &nrows, &status);
    fits_get_num_cols(f, &ncols, &status);
    check_fits(status, ErrorCode::kDataLoss, path, "cannot read table size of HDU " + std::to_string(index));
    info.naxes[0] = ncols;
    info.naxes[1] = nrows;
  }
  return info;
}

void check_data_present(fitsfile* f, const std::string& path, std::int64_t file_size, const std::string& what) {
  int status = 0;
  LONGLONG headstart = 0, datastart = 0, dataend = 0;
  check_fits(fits_get_hduaddrll(f, &headstart, &datastart, &dataend, &status), ErrorCode::kDataLoss, path,
             "cannot locate data of " + what);
  // dataend includes the padding to a whole 2880-byte block, which the standard requires and
  // CFITSIO reads: a file ending before it is truncated.
  if (dataend > file_size)
    core::fail(ErrorCode::kDataLoss, path + ": truncated FITS file: the data of " + what + " end at byte " +
                                         std::to_string(static_cast<long long>(dataend)) + " but the file has " +
                                         std::to_string(file_size) + " bytes");
}

bool move_to_hdu(fitsfile* f, const std::string& path, std::int64_t file_size, int index) {
  int current = 0;
  fits_get_hdu_num(f, &current);  // 1-based
  int status = 0;
  if (index + 1 <= current) {
    int type = 0;
    check_fits(fits_movabs_hdu(f, index + 1, &type, &status), ErrorCode::kDataLoss, path,
               "cannot move to HDU " + std::to_string(index));
    return true;
  }
  while (current < index + 1) {
    LONGLONG headstart = 0, datastart = 0, dataend = 0;
    check_fits(fits_get_hduaddrll(f, &headstart, &datastart, &dataend, &status), ErrorCode::kDataLoss, path,
               "cannot locate HDU " + std::to_string(current - 1));
    // CFITSIO parses a compressed image's keywords while moving to it: check them first.
    if (dataend < file_size)
      check_raw_header(read_raw_header(path, dataend, file_size), path, "HDU " + std::to_string(current));
    int type = 0;
    if (fits_movrel_hdu(f, 1, &type, &status) != 0) {
      // A clean end of file: the previous HDU (with padding) reaches the end of the file. CFITSIO
      // still points at the previous HDU afterwards.
      if (status == END_OF_FILE && dataend >= file_size) {
        fits_clear_errmsg();
        return false;
      }
      fail_fits(ErrorCode::kDataLoss, path,
                "corrupt or truncated header of HDU " + std::to_string(current) + " at byte " +
                    std::to_string(static_cast<long long>(dataend)),
                status);
    }
    ++current;
  }
  return true;
}

std::vector<std::string> read_raw_header(const std::string& path, std::int64_t offset, std::int64_t file_size) {
  std::ifstream in(path, std::ios::binary);
  std::vector<std::string> cards;
  if (!in || offset < 0) return {};
  in.seekg(offset);
  // CFITSIO parses the cards before it has found END (or the end of the file), so without an END
  // every whole card up to the end of the file counts.
  char card[80];
  for (std::int64_t at = offset; at + 80 <= file_size; at += 80) {
    if (!in.read(card, sizeof card)) break;
    if (std::memcmp(card, "END     ", 8) == 0) break;
    cards.emplace_back(card, sizeof card);
  }
  return cards;
}

std::optional<HduInfo> find_hdu(const FitsFile& file, const std::function<bool(const HduInfo&)>& visit,
                                std::vector<HduInfo>* seen) {
  for (int index = 0;; ++index) {
    if (!move_to_hdu(file.get(), file.path(), file.file_size(), index)) return std::nullopt;
    HduInfo info = current_hdu_info(file.get(), file.path(), index);
    if (seen) seen->push_back(info);
    if (visit(info)) return info;
  }
}

std::optional<HduInfo> find_selected_hdu(const FitsFile& file, const HduSelector& sel, std::vector<HduInfo>* seen) {
  const std::string& path = file.path();
  if (const int* i = sel.as_index()) {
    if (*i < 0) core::fail(core::ErrorCode::kInvalidArgument, path + ": negative HDU index " + std::to_string(*i));
    auto found = find_hdu(file, [&](const HduInfo& h) { return h.index == *i; }, seen);
    if (!found)
      core::fail(core::ErrorCode::kNotFound, path + ": no HDU " + std::to_string(*i) + " (the file has " +
                                                 std::to_string(seen->size()) + " HDUs, numbered from 0)");
    return found;
  }
  if (const std::string* name = sel.as_name()) {
    auto found = find_hdu(file, [&](const HduInfo& h) { return extname_matches(h, *name); }, seen);
    if (!found)
      core::fail(core::ErrorCode::kNotFound,
                 path + ": no HDU with EXTNAME '" + *name + "' (found: " + describe_all(*seen) + ")");
    return found;
  }
  return std::nullopt;
}

bool extname_matches(const HduInfo& info, const std::string& name) {
  auto upper = [](std::string s) {
    s = trim(std::move(s));
    for (auto& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    return s;
  };
  const std::string want = upper(name);
  if (!info.extname.empty()) return upper(info.extname) == want;
  return info.index == 0 && want == "PRIMARY";
}

std::string describe_all(const std::vector<HduInfo>& hdus) {
  std::string s;
  for (const auto& h : hdus) {
    if (!s.empty()) s += "; ";
    s += h.describe();
  }
  return s.empty() ? "none" : s;
}

}  // namespace anacal::io::detail
