/* Writes the FITS seed corpus of fuzz/corpus/{fits_image,fits_header} with CFITSIO:
 *   cc fuzz/make_corpus.c -o /tmp/make_corpus -lcfitsio && (cd fuzz/corpus && /tmp/make_corpus)
 * Small images (16x16) so that mutations reach every part of the file quickly. */
#include <fitsio.h>
#include <stdio.h>
#include <stdlib.h>

static void check(int status, const char* what) {
  if (status) {
    fprintf(stderr, "%s: ", what);
    fits_report_error(stderr, status);
    exit(1);
  }
}

/* One 16x16 image; algorithm 0 = uncompressed. `keys` selects the WCS cards. */
static void image(const char* path, int bitpix, int algorithm, int lossless, long tile, int keys) {
  fitsfile* f;
  int st = 0;
  long naxes[2] = {16, 16};
  double v[256];
  remove(path);
  fits_create_diskfile(&f, path, &st);
  if (algorithm) {
    fits_set_compression_type(f, algorithm, &st);
    if (tile) {
      long t[2] = {tile, tile};
      fits_set_tile_dim(f, 2, t, &st);
    }
    if (lossless) fits_set_quantize_level(f, 0.0f, &st);
  }
  fits_create_img(f, bitpix, 2, naxes, &st);
  for (int i = 0; i < 256; ++i) v[i] = (i * 37) % 101 + (bitpix < 0 ? 0.25 * (i % 7) : 0);
  if (keys == 1) {
    double s = 0.168;
    fits_write_key(f, TDOUBLE, "PIXSCALE", &s, "arcsec", &st);
  } else if (keys == 2) {
    double cd = 0.2 / 3600, zero = 0;
    fits_write_key(f, TDOUBLE, "CD1_1", &cd, NULL, &st);
    fits_write_key(f, TDOUBLE, "CD1_2", &zero, NULL, &st);
    fits_write_key(f, TDOUBLE, "CD2_1", &zero, NULL, &st);
    fits_write_key(f, TDOUBLE, "CD2_2", &cd, NULL, &st);
  } else if (keys == 3) {
    double c1 = -0.2 / 3600, c2 = 0.2 / 3600;
    fits_write_key(f, TDOUBLE, "CDELT1", &c1, NULL, &st);
    fits_write_key(f, TDOUBLE, "CDELT2", &c2, NULL, &st);
  }
  if (bitpix == SHORT_IMG && !algorithm) {
    double bscale = 0.5, bzero = 10;
    fits_write_key(f, TDOUBLE, "BSCALE", &bscale, NULL, &st);
    fits_write_key(f, TDOUBLE, "BZERO", &bzero, NULL, &st);
    fits_set_bscale(f, 1.0, 0.0, &st);
  }
  switch (bitpix) {
    case BYTE_IMG: { unsigned char b[256]; for (int i = 0; i < 256; ++i) b[i] = (unsigned char)v[i];
      fits_write_img(f, TBYTE, 1, 256, b, &st); break; }
    case SHORT_IMG: { short s[256]; for (int i = 0; i < 256; ++i) s[i] = (short)v[i];
      fits_write_img(f, TSHORT, 1, 256, s, &st); break; }
    case LONG_IMG: { int n[256]; for (int i = 0; i < 256; ++i) n[i] = (int)v[i];
      fits_write_img(f, TINT, 1, 256, n, &st); break; }
    case FLOAT_IMG: { float x[256]; for (int i = 0; i < 256; ++i) x[i] = (float)v[i];
      fits_write_img(f, TFLOAT, 1, 256, x, &st); break; }
    default: fits_write_img(f, TDOUBLE, 1, 256, v, &st);
  }
  fits_close_file(f, &st);
  check(st, path);
}

/* Primary without data, a table, then an image named SCI. */
static void multi(const char* path) {
  fitsfile* f;
  int st = 0;
  long naxes[2] = {8, 8};
  char* ttype[] = {"X"};
  char* tform[] = {"1E"};
  float x[8] = {1, 2, 3, 4, 5, 6, 7, 8};
  remove(path);
  fits_create_diskfile(&f, path, &st);
  fits_create_img(f, 8, 0, NULL, &st);
  fits_create_tbl(f, BINARY_TBL, 8, 1, ttype, tform, NULL, "CAT", &st);
  fits_write_col(f, TFLOAT, 1, 1, 1, 8, x, &st);
  fits_create_img(f, FLOAT_IMG, 2, naxes, &st);
  fits_write_key(f, TSTRING, "EXTNAME", "SCI", NULL, &st);
  float p[64];
  for (int i = 0; i < 64; ++i) p[i] = (float)i;
  fits_write_img(f, TFLOAT, 1, 64, p, &st);
  fits_close_file(f, &st);
  check(st, path);
}

int main(void) {
  image("fits_image/plain_f32_pixscale.fits", FLOAT_IMG, 0, 0, 0, 1);
  image("fits_image/plain_i16_bscale.fits", SHORT_IMG, 0, 0, 0, 2);
  image("fits_image/plain_u8.fits", BYTE_IMG, 0, 0, 0, 0);
  image("fits_image/plain_f64_cdelt.fits", DOUBLE_IMG, 0, 0, 0, 3);
  image("fits_image/rice_i16_rows.fits", SHORT_IMG, RICE_1, 0, 0, 0);
  image("fits_image/rice_i32_tiles.fits", LONG_IMG, RICE_1, 0, 8, 1);
  image("fits_image/rice_u8_tiles.fits", BYTE_IMG, RICE_1, 0, 4, 0);
  image("fits_image/rice_f32_quantised.fits", FLOAT_IMG, RICE_1, 0, 8, 0);
  image("fits_image/gzip1_f32_lossless.fits", FLOAT_IMG, GZIP_1, 1, 0, 0);
  image("fits_image/gzip2_f64_lossless.fits", DOUBLE_IMG, GZIP_2, 1, 8, 0);
  image("fits_image/gzip1_i16.fits", SHORT_IMG, GZIP_1, 0, 8, 0);
  image("fits_image/hcompress_i16.fits", SHORT_IMG, HCOMPRESS_1, 0, 16, 0);
  image("fits_image/plio_i16.fits", SHORT_IMG, PLIO_1, 0, 16, 0);
  multi("fits_image/multi_hdu_sci.fits");
  image("fits_header/pixscale.fits", FLOAT_IMG, 0, 0, 0, 1);
  image("fits_header/cd.fits", FLOAT_IMG, 0, 0, 0, 2);
  image("fits_header/cdelt.fits", FLOAT_IMG, 0, 0, 0, 3);
  image("fits_header/rice_cd.fits", LONG_IMG, RICE_1, 0, 8, 2);
  multi("fits_header/multi_hdu_sci.fits");
  return 0;
}
