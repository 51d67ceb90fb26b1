// Validation of tile-compressed images (the FITS tiled-image convention) before CFITSIO decodes
// them. CFITSIO 4.2.0 trusts the binary table: tile sizes, descriptors, dithering offsets and the
// streams' own headers are used to size and index buffers, and mutated files overwrite the heap.
// Everything a decoder indexes with is checked here against the table itself.
#include <fitsio.h>
#include <zlib.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include "fits_handle.h"

// CFITSIO's Rice decoders (exported by libcfitsio, declared only in its private fitsio2.h).
extern "C" {
int fits_rdecomp(unsigned char* c, int clen, unsigned int array[], int nx, int nblock);
int fits_rdecomp_short(unsigned char* c, int clen, unsigned short array[], int nx, int nblock);
int fits_rdecomp_byte(unsigned char* c, int clen, unsigned char array[], int nx, int nblock);
}

namespace anacal::io::detail {
namespace {

using core::ErrorCode;

std::string upper(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

// The value text of a header card ("'text'", "16", "T"), nullopt for cards without '=' in
// column 9. Column 10 is taken as part of the value: CFITSIO still finds a card "KEY     =x 8"
// and then fails to parse it, leaving its own variable zeroed.
std::optional<std::string> card_value(const std::string& card) {
  if (card.size() < 10 || card[8] != '=') return std::nullopt;
  std::size_t i = 9;
  while (i < card.size() && card[i] == ' ') ++i;
  if (i < card.size() && card[i] == '\'') {
    std::size_t j = i + 1;
    for (; j < card.size(); ++j) {
      if (card[j] != '\'') continue;
      if (j + 1 < card.size() && card[j + 1] == '\'') {
        ++j;
        continue;
      }
      break;
    }
    return card.substr(i, std::min(j + 1, card.size()) - i);
  }
  const auto slash = card.find('/', i);
  return trim(card.substr(i, slash == std::string::npos ? std::string::npos : slash - i));
}

// Keywords of one HDU from its raw cards. CFITSIO looks keywords up from its current header
// position, so of duplicated keywords it may use any: a keyword given twice with different
// values is refused.
class RawHeader {
 public:
  RawHeader(const std::vector<std::string>& cards, std::string path, std::string what)
      : path_(std::move(path)), what_(std::move(what)) {
    for (const auto& card : cards) {
      const std::string key = trim(card.substr(0, std::min<std::size_t>(8, card.size())));
      if (key.empty() || key == "COMMENT" || key == "HISTORY") continue;
      if (auto v = card_value(card)) values_.emplace_back(key, *v);
    }
  }

  [[noreturn]] void fail(ErrorCode code, const std::string& problem) const {
    core::fail(code, path_ + ": " + what_ + " (tile-compressed image): " + problem);
  }

  // The value text of `key`, nullopt if absent.
  std::optional<std::string> value_text(const std::string& key) const {
    std::optional<std::string> out;
    for (const auto& [k, v] : values_) {
      if (k != key) continue;
      if (out && *out != v) fail(ErrorCode::kInvalidArgument, "keyword " + key + " is given twice with different values");
      out = v;
    }
    return out;
  }

  std::optional<long long> integer(const std::string& key) const {
    auto v = value_text(key);
    if (!v) return std::nullopt;
    long long out = 0;
    const char* b = v->data();
    const char* e = b + v->size();
    if (b != e && *b == '+') ++b;
    const auto res = std::from_chars(b, e, out);
    if (v->empty() || res.ec != std::errc() || res.ptr != e)
      fail(ErrorCode::kInvalidArgument, "keyword " + key + " = " + *v + " is not an integer");
    return out;
  }
  long long required_integer(const std::string& key) const {
    auto v = integer(key);
    if (!v) fail(ErrorCode::kInvalidArgument, "required keyword " + key + " is missing");
    return *v;
  }

  std::optional<double> real(const std::string& key) const {
    auto v = value_text(key);
    if (!v) return std::nullopt;
    std::string t = *v;
    std::replace(t.begin(), t.end(), 'D', 'E');
    std::replace(t.begin(), t.end(), 'd', 'e');
    double out = 0;
    const char* b = t.data();
    if (!t.empty() && *b == '+') ++b;
    const auto res = std::from_chars(b, t.data() + t.size(), out);
    if (t.empty() || res.ec != std::errc() || res.ptr != t.data() + t.size() || !std::isfinite(out))
      fail(ErrorCode::kInvalidArgument, "keyword " + key + " = " + *v + " is not a finite number");
    return out;
  }

  std::optional<std::string> string(const std::string& key) const {
    auto v = value_text(key);
    if (!v) return std::nullopt;
    if (v->size() < 2 || v->front() != '\'' || v->back() != '\'')
      fail(ErrorCode::kInvalidArgument, "keyword " + key + " = " + *v + " is not a string");
    return trim(v->substr(1, v->size() - 2));
  }

 private:
  std::string path_, what_;
  std::vector<std::pair<std::string, std::string>> values_;
};

std::string key_n(const char* base, long long n) { return base + std::to_string(n); }

// A variable-length array column: "1PB(max)", "PB", "1QI" -> element type 'B', 'I'.
struct VlaColumn {
  int number = 0;  // 1-based
  char type = 0;
  int element_bytes = 0;
};

int element_bytes_of(char type) {
  switch (type) {
    case 'B': return 1;
    case 'I': return 2;
    case 'J':
    case 'E': return 4;
    case 'K':
    case 'D': return 8;
    default: return 0;
  }
}

std::optional<VlaColumn> vla_column(const RawHeader& h, int number, const std::string& name) {
  auto form = h.string(key_n("TFORM", number));
  if (!form) h.fail(ErrorCode::kInvalidArgument, "column " + name + " has no TFORM" + std::to_string(number));
  std::string t = upper(*form);
  std::size_t i = 0;
  while (i < t.size() && std::isdigit(static_cast<unsigned char>(t[i]))) ++i;
  const std::string repeat = t.substr(0, i);
  if (i + 1 >= t.size() || (t[i] != 'P' && t[i] != 'Q') || (!repeat.empty() && repeat != "0" && repeat != "1"))
    h.fail(ErrorCode::kInvalidArgument, "column " + name + " (TFORM" + std::to_string(number) + " = '" + *form +
                                            "') is not a variable-length array column");
  VlaColumn c;
  c.number = number;
  c.type = t[i + 1];
  c.element_bytes = element_bytes_of(c.type);
  if (c.element_bytes == 0)
    h.fail(ErrorCode::kInvalidArgument, "column " + name + " (TFORM" + std::to_string(number) + " = '" + *form +
                                            "') has an unsupported element type");
  return c;
}

// Rice streams are decoded once into scratch memory with a padded copy of the bytes: CFITSIO's
// decoder reads past the end of a malformed stream before noticing. A stream that decodes without
// error here never left its bytes, so CFITSIO's own decode of the unpadded bytes is the same.
bool rice_stream_ok(const std::vector<unsigned char>& bytes, long long pixels, int bytepix, int blocksize) {
  if (bytes.size() < 4) return false;
  // Past the end, each pixel reads at most 5 bytes (bytepix <= 4) and a block's header 2; 0xFF
  // stops the decoder's leading-zero scan.
  std::vector<unsigned char> padded(bytes);
  padded.resize(bytes.size() + static_cast<std::size_t>(blocksize) * 8 + 64, 0xFF);
  const int clen = static_cast<int>(bytes.size());
  const int nx = static_cast<int>(pixels);
  int status = 0;
  if (bytepix == 1) {
    std::vector<unsigned char> out(static_cast<std::size_t>(pixels));
    status = fits_rdecomp_byte(padded.data(), clen, out.data(), nx, blocksize);
  } else if (bytepix == 2) {
    std::vector<unsigned short> out(static_cast<std::size_t>(pixels));
    status = fits_rdecomp_short(padded.data(), clen, out.data(), nx, blocksize);
  } else {
    std::vector<unsigned int> out(static_cast<std::size_t>(pixels));
    status = fits_rdecomp(padded.data(), clen, out.data(), nx, blocksize);
  }
  fits_clear_errmsg();
  return status == 0;
}

// What the keyword checks establish.
struct CompressedLayout {
  std::string algorithm;  // upper case
  int ndim = 0;
  long long size[6] = {0}, tile[6] = {0}, ntiles[6] = {0};
  long long rows = 0, heap_bytes = 0;
  long long blocksize = 32, bytepix = 4;  // Rice
  bool rice = false, gzip = false;
};

// Keyword checks: everything CFITSIO 4.2.0 uses to size or index memory while opening the HDU
// (it divides by ZTILEn and ZVAL1 there) and later while decoding.
CompressedLayout check_keywords(const RawHeader& h) {
  CompressedLayout l;
  const auto type = h.string("ZCMPTYPE");
  if (!type) h.fail(ErrorCode::kInvalidArgument, "required keyword ZCMPTYPE is missing");
  l.algorithm = upper(*type);
  l.rice = l.algorithm == "RICE_1" || l.algorithm == "RICE_ONE";
  l.gzip = l.algorithm == "GZIP_1" || l.algorithm == "GZIP_2";
  if (!l.rice && !l.gzip && l.algorithm != "HCOMPRESS_1" && l.algorithm != "PLIO_1")
    h.fail(ErrorCode::kInvalidArgument,
           "ZCMPTYPE = '" + *type + "' is not a supported compression (RICE_1, GZIP_1, GZIP_2)");

  const long long zbitpix = h.required_integer("ZBITPIX");
  if (zbitpix != 8 && zbitpix != 16 && zbitpix != 32 && zbitpix != 64 && zbitpix != -32 && zbitpix != -64)
    h.fail(ErrorCode::kInvalidArgument, "ZBITPIX = " + std::to_string(zbitpix) + " is not a FITS BITPIX");

  // Geometry: tiles no larger than the image, one table row per tile.
  const long long znaxis = h.required_integer("ZNAXIS");
  if (znaxis < 1 || znaxis > 6)
    h.fail(ErrorCode::kInvalidArgument, "ZNAXIS = " + std::to_string(znaxis) + " is outside [1, 6]");
  l.ndim = static_cast<int>(znaxis);
  long long expected_rows = 1, tile_pixels = 1;
  for (int a = 0; a < l.ndim; ++a) {
    const std::string zk = key_n("ZNAXIS", a + 1), tk = key_n("ZTILE", a + 1);
    l.size[a] = h.required_integer(zk);
    if (l.size[a] <= 0 || l.size[a] > (1LL << 31) - 1)
      h.fail(ErrorCode::kInvalidArgument, zk + " = " + std::to_string(l.size[a]) + " is not a positive image size");
    // The convention's defaults: whole rows.
    l.tile[a] = h.integer(tk).value_or(a == 0 ? l.size[0] : 1);
    if (l.tile[a] < 1 || l.tile[a] > l.size[a])
      h.fail(ErrorCode::kInvalidArgument, tk + " = " + std::to_string(l.tile[a]) + " is outside [1, " + zk + " = " +
                                              std::to_string(l.size[a]) + "]");
    l.ntiles[a] = (l.size[a] + l.tile[a] - 1) / l.tile[a];
    if (expected_rows > ((1LL << 31) - 1) / l.ntiles[a] || tile_pixels > ((1LL << 31) - 1) / l.tile[a])
      h.fail(ErrorCode::kInvalidArgument, "too many or too large tiles");
    expected_rows *= l.ntiles[a];
    tile_pixels *= l.tile[a];
  }
  const long long naxis1 = h.required_integer("NAXIS1");
  l.rows = h.required_integer("NAXIS2");
  if (naxis1 < 0 || naxis1 > (1LL << 31) || l.rows < 0 || l.rows > (1LL << 31))
    h.fail(ErrorCode::kInvalidArgument, "NAXIS1 / NAXIS2 of the table out of range");
  if (l.rows != expected_rows)
    h.fail(ErrorCode::kInvalidArgument, "the table has " + std::to_string(l.rows) +
                                            " rows (NAXIS2) but ZNAXISn/ZTILEn give " + std::to_string(expected_rows) +
                                            " tiles");
  const long long pcount = h.integer("PCOUNT").value_or(0);
  const long long theap = h.integer("THEAP").value_or(naxis1 * l.rows);
  if (pcount < 0 || pcount > (1LL << 60) || theap < naxis1 * l.rows || theap > naxis1 * l.rows + pcount)
    h.fail(ErrorCode::kInvalidArgument, "inconsistent NAXIS1/PCOUNT/THEAP");
  l.heap_bytes = naxis1 * l.rows + pcount - theap;

  // Rice parameters (ZNAMEn = 'BLOCKSIZE' / 'BYTEPIX'; files before 2006 had ZNAME2 = 'NOISEBIT'
  // and 4-byte pixels, which CFITSIO assumes then).
  if (l.rice) {
    l.blocksize = h.required_integer("ZVAL1");
    const bool old_format = upper(h.string("ZNAME2").value_or("")) == "NOISEBIT";
    l.bytepix = old_format ? 4 : h.integer("ZVAL2").value_or(4);
    if (l.blocksize < 1 || l.blocksize > 64)
      h.fail(ErrorCode::kInvalidArgument, "Rice BLOCKSIZE ZVAL1 = " + std::to_string(l.blocksize) +
                                              " is outside [1, 64] (the convention uses 16 or 32)");
    if (l.bytepix != 1 && l.bytepix != 2 && l.bytepix != 4 && l.bytepix != 8)
      h.fail(ErrorCode::kInvalidArgument, "Rice BYTEPIX ZVAL2 = " + std::to_string(l.bytepix) + " is not 1, 2, 4 or 8");
  }

  // Quantisation of floating-point images.
  bool dithered = zbitpix < 0;  // CFITSIO's default for quantised floats without ZQUANTIZ
  if (const auto quantiz = h.string("ZQUANTIZ")) {
    const std::string q = upper(*quantiz);
    if (q != "NONE" && q != "NO_DITHER" && q != "SUBTRACTIVE_DITHER_1" && q != "SUBTRACTIVE_DITHER_2")
      h.fail(ErrorCode::kInvalidArgument, "ZQUANTIZ = '" + *quantiz + "' is not a known quantisation method");
    dithered = q == "SUBTRACTIVE_DITHER_1" || q == "SUBTRACTIVE_DITHER_2";
  }
  // The dither offset indexes a 10000-entry random table.
  if (const auto d = h.integer("ZDITHER0"); d && (*d < 1 || *d > 10000) && dithered)
    h.fail(ErrorCode::kInvalidArgument, "ZDITHER0 = " + std::to_string(*d) + " is outside [1, 10000]");
  if (const auto z = h.real("ZSCALE"); z && *z == 0)
    h.fail(ErrorCode::kInvalidArgument, "ZSCALE = 0 (every pixel would be ZZERO)");
  h.real("ZZERO");
  return l;
}

std::vector<std::string> current_cards(fitsfile* f, const std::string& path) {
  int status = 0, nkeys = 0, more = 0;
  check_fits(fits_get_hdrspace(f, &nkeys, &more, &status), ErrorCode::kDataLoss, path, "cannot read header");
  std::vector<std::string> cards;
  for (int i = 1; i <= nkeys; ++i) {
    char card[FLEN_CARD] = {0};
    check_fits(fits_read_record(f, i, card, &status), ErrorCode::kDataLoss, path, "cannot read header card");
    cards.emplace_back(card);
  }
  return cards;
}

// CFITSIO inflates a GZIP tile into a buffer it grows without bound and, when inflation fails,
// goes on to test an uninitialised size. The stream must inflate completely into at most 8 bytes
// per pixel, to a whole number (1, 2, 4 or 8) of bytes per pixel.
bool gzip_stream_ok(const std::vector<unsigned char>& bytes, long long pixels) {
  std::vector<unsigned char> out(static_cast<std::size_t>(pixels) * 8);
  z_stream z{};
  if (inflateInit2(&z, 15 + 16) != Z_OK) return false;
  z.next_in = const_cast<unsigned char*>(bytes.data());
  z.avail_in = static_cast<uInt>(bytes.size());
  z.next_out = out.data();
  z.avail_out = static_cast<uInt>(out.size());
  const int rc = inflate(&z, Z_FINISH);
  const unsigned long total = z.total_out;
  inflateEnd(&z);
  if (rc != Z_STREAM_END) return false;
  const auto n = static_cast<unsigned long>(pixels);
  return total == n || total == 2 * n || total == 4 * n || total == 8 * n;
}

}  // namespace

void check_raw_header(const std::vector<std::string>& cards, const std::string& path, const std::string& what) {
  // CFITSIO 4.2.0 (ffgttb) reads a table's eight mandatory cards by position and, for a malformed
  // card or TFIELDS above 999, may return no error with TFIELDS unset or unchecked; the table is
  // then opened with that many column structures allocated and initialised (fuzz_fits_image).
  // CFITSIO also opens 'A3DTABLE' and '3DTABLE' extensions as binary tables.
  std::string xtension;
  if (!cards.empty() && cards[0].compare(0, 8, "XTENSION") == 0)
    if (const auto v = card_value(cards[0]); v && v->size() >= 2 && v->front() == '\'')
      xtension = upper(trim(v->substr(1, v->size() - 2)));
  const bool binary = xtension == "BINTABLE" || xtension == "A3DTABLE" || xtension == "3DTABLE";
  const bool table = binary || xtension == "TABLE";
  if (table) {
    static const char* const kMandatory[] = {"BITPIX", "NAXIS", "NAXIS1", "NAXIS2", "PCOUNT", "GCOUNT", "TFIELDS"};
    for (int i = 0; i < 7; ++i) {
      std::string key = kMandatory[i];
      const std::size_t n = static_cast<std::size_t>(i) + 1;
      key.resize(8, ' ');
      long long v = -1;
      if (n < cards.size() && cards[n].compare(0, 8, key) == 0) {
        if (const auto text = card_value(cards[n])) {
          const auto res = std::from_chars(text->data(), text->data() + text->size(), v);
          if (res.ec != std::errc() || res.ptr != text->data() + text->size()) v = -1;
        }
      }
      const bool tfields = i == 6;
      if (v < 0 || (tfields && v > 999))
        core::fail(ErrorCode::kDataLoss, path + ": " + what + ": corrupt table header: card " + std::to_string(n + 1) +
                                             " must be " + kMandatory[i] + " = " +
                                             (tfields ? "a number of columns in [0, 999]" : "a non-negative integer"));
    }
  }
  // Column names and formats are copied into fixed buffers (TTYPEn with strcpy into 70 bytes:
  // an unquoted 70-character value aborts the process). CFITSIO ends a keyword name at a blank
  // or '=' anywhere, so the name is taken as it does; the standard form is required.
  if (table) {
    for (std::size_t n = 0; n < cards.size(); ++n) {
      const std::string& card = cards[n];
      const std::string name = card.substr(0, card.find_first_of(" =", 0));
      std::size_t digits = 0;
      for (const char* prefix : {"TTYPE", "TFORM", "TUNIT", "TDISP", "TDIM"}) {
        const std::size_t len = std::strlen(prefix);
        if (name.size() > len && name.compare(0, len, prefix) == 0 &&
            std::all_of(name.begin() + static_cast<long>(len), name.end(),
                        [](char c) { return c >= '0' && c <= '9'; }))
          digits = name.size() - len;
      }
      if (digits == 0) continue;
      const auto v = card_value(card);
      if (name.size() > 8 || !v || v->size() < 2 || v->front() != '\'' || v->back() != '\'')
        core::fail(ErrorCode::kDataLoss, path + ": " + what + ": corrupt table header: card " + std::to_string(n + 1) +
                                             " (" + name + ") is not of the form " + name + " = 'text'");
    }
  }
  if (!binary) return;
  // CFITSIO reads ZIMAGE's value from its first character, whatever follows, and ends the name
  // at the first blank: any card starting with ZIMAGE that is not plainly F counts.
  bool zimage = false;
  for (const auto& card : cards)
    if (card.compare(0, 6, "ZIMAGE") == 0) {
      const auto v = card_value(card);
      zimage = zimage || !v || v->empty() || (*v)[0] != 'F';
    }
  if (zimage) check_keywords(RawHeader(cards, path, what));
}

void check_compressed_image(fitsfile* f, const std::string& path, const std::string& what, bool check_streams) {
  int status = 0;
  if (!fits_is_compressed_image(f, &status)) {
    fits_clear_errmsg();
    return;
  }
  const RawHeader h(current_cards(f, path), path, what);
  const CompressedLayout l = check_keywords(h);

  // HCOMPRESS_1 takes its output size from the stream and PLIO_1 reads as far as the stream's
  // own length word says, without bounds: refused rather than decoded.
  if (l.algorithm == "HCOMPRESS_1" || l.algorithm == "PLIO_1")
    h.fail(ErrorCode::kInvalidArgument,
           "ZCMPTYPE = '" + l.algorithm +
               "' is not supported (its CFITSIO decoder is unsafe on untrusted data); decompress the file "
               "first, e.g. 'funpack -O plain.fits " + path + "', or recompress it with RICE_1 ('fpack -r')");
  if (l.ndim != 2)
    h.fail(ErrorCode::kInvalidArgument, "ZNAXIS = " + std::to_string(l.ndim) + " (only 2-D images are read)");

  // Columns.
  const long long tfields = h.required_integer("TFIELDS");
  if (tfields < 1 || tfields > 999) h.fail(ErrorCode::kInvalidArgument, "TFIELDS = " + std::to_string(tfields));
  std::optional<VlaColumn> compressed, gzip_compressed, uncompressed;
  int zscale_col = 0, zzero_col = 0;
  for (int n = 1; n <= tfields; ++n) {
    const std::string name = upper(h.string(key_n("TTYPE", n)).value_or(""));
    if (name == "COMPRESSED_DATA") compressed = vla_column(h, n, name);
    else if (name == "GZIP_COMPRESSED_DATA") gzip_compressed = vla_column(h, n, name);
    else if (name == "UNCOMPRESSED_DATA") uncompressed = vla_column(h, n, name);
    else if (name == "ZSCALE") zscale_col = n;
    else if (name == "ZZERO") zzero_col = n;
  }
  if (!compressed) h.fail(ErrorCode::kInvalidArgument, "the table has no COMPRESSED_DATA column");
  if (compressed->type != 'B' || (gzip_compressed && gzip_compressed->type != 'B'))
    h.fail(ErrorCode::kInvalidArgument, "compressed tiles must be byte arrays (TFORM 1PB or 1QB)");

  auto descriptor = [&](const VlaColumn& c, long long row) {
    LONGLONG repeat = 0, offset = 0;
    int st = 0;
    if (fits_read_descriptll(f, c.number, row, &repeat, &offset, &st) != 0) {
      fits_clear_errmsg();
      h.fail(ErrorCode::kDataLoss, "cannot read the descriptor of tile " + std::to_string(row));
    }
    if (repeat < 0 || offset < 0 || repeat > l.heap_bytes / c.element_bytes ||
        offset > l.heap_bytes - repeat * c.element_bytes)
      h.fail(ErrorCode::kInvalidArgument, "the descriptor of tile " + std::to_string(row) + " (" +
                                              std::to_string(static_cast<long long>(repeat)) + " elements at heap byte " +
                                              std::to_string(static_cast<long long>(offset)) +
                                              ") points outside the heap of " + std::to_string(l.heap_bytes) + " bytes");
    return static_cast<long long>(repeat);
  };
  auto column_value = [&](int col, long long row) {
    double v = 0;
    int anynul = 0, st = 0;
    if (fits_read_col(f, TDOUBLE, col, row, 1, 1, nullptr, &v, &anynul, &st) != 0) {
      fits_clear_errmsg();
      h.fail(ErrorCode::kDataLoss, "cannot read column " + std::to_string(col) + " of tile " + std::to_string(row));
    }
    return v;
  };

  std::vector<unsigned char> stream;
  for (long long ty = 0; ty < l.ntiles[1]; ++ty) {
    for (long long tx = 0; tx < l.ntiles[0]; ++tx) {
      const long long row = ty * l.ntiles[0] + tx + 1;
      const long long pixels =
          std::min(l.tile[0], l.size[0] - tx * l.tile[0]) * std::min(l.tile[1], l.size[1] - ty * l.tile[1]);
      const long long nbytes = descriptor(*compressed, row);
      const long long gzip_bytes = gzip_compressed ? descriptor(*gzip_compressed, row) : 0;
      // CFITSIO copies an uncompressed tile straight into the tile's pixel buffer.
      if (uncompressed) {
        const long long n = descriptor(*uncompressed, row);
        if (n != 0 && n != pixels)
          h.fail(ErrorCode::kInvalidArgument, "UNCOMPRESSED_DATA of tile " + std::to_string(row) + " has " +
                                                  std::to_string(n) + " elements, the tile " + std::to_string(pixels));
      }
      if (zscale_col) {
        const double z = column_value(zscale_col, row);
        if (!std::isfinite(z) || (z == 0 && nbytes > 0))
          h.fail(ErrorCode::kInvalidArgument, "ZSCALE of tile " + std::to_string(row) + " is " + std::to_string(z));
      }
      if (zzero_col && !std::isfinite(column_value(zzero_col, row)))
        h.fail(ErrorCode::kInvalidArgument, "ZZERO of tile " + std::to_string(row) + " is not finite");
      if (!check_streams) continue;
      // The stream CFITSIO will decode: COMPRESSED_DATA, else GZIP_COMPRESSED_DATA.
      const VlaColumn* column = nbytes > 0 ? &*compressed : gzip_bytes > 0 ? &*gzip_compressed : nullptr;
      if (!column) continue;
      const long long n = nbytes > 0 ? nbytes : gzip_bytes;
      stream.assign(static_cast<std::size_t>(n), 0);
      int anynul = 0, st = 0;
      unsigned char nul = 0;
      if (fits_read_col(f, TBYTE, column->number, row, 1, n, &nul, stream.data(), &anynul, &st) != 0) {
        fits_clear_errmsg();
        h.fail(ErrorCode::kDataLoss, "cannot read the compressed bytes of tile " + std::to_string(row));
      }
      const bool rice_stream = nbytes > 0 && l.rice;
      const bool ok = rice_stream ? rice_stream_ok(stream, pixels, static_cast<int>(std::min<long long>(l.bytepix, 4)),
                                                   static_cast<int>(l.blocksize))
                                  : gzip_stream_ok(stream, pixels);
      if (!ok)
        h.fail(ErrorCode::kDataLoss, std::string("the ") + (rice_stream ? "RICE_1" : "GZIP") + " stream of tile " +
                                         std::to_string(row) + " is corrupt");
    }
  }
}

void check_scaling(fitsfile* f, const std::string& path, const std::string& what) {
  auto fail = [&](const std::string& problem) { core::fail(ErrorCode::kInvalidArgument, path + ": " + what + ": " + problem); };
  for (const char* key : {"BSCALE", "BZERO"}) {
    double v = 0;
    int status = 0;
    if (fits_read_key(f, TDOUBLE, key, &v, nullptr, &status) != 0) {
      fits_clear_errmsg();
      if (status == KEY_NO_EXIST) continue;
      fail(std::string(key) + " is not a number");
    }
    if (!std::isfinite(v)) fail(std::string(key) + " is not finite");
    if (std::strcmp(key, "BSCALE") == 0 && v == 0) fail("BSCALE = 0 (every pixel would be BZERO)");
  }
}

}  // namespace anacal::io::detail
