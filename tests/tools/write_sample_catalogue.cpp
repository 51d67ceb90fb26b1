// Writes a small catalogue with known rows of every column type, as FITS (sample.fits) and ECSV
// (sample.ecsv), for the Python astropy test (tests/python/test_catalogue_astropy.py, which holds
// the same values).
#include <cstdint>
#include <iostream>
#include <vector>

#include "anacal/core/error.h"
#include "anacal/io/table.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: write_sample_catalogue OUTPUT_DIR\n";
    return 2;
  }
  using namespace anacal;
  const std::string dir = argv[1];
  io::Table t;
  t.add("id", std::vector<std::int64_t>{1, 2, 3, std::int64_t{1} << 40, -(std::int64_t{1} << 62)}, "",
        "object id");
  t.add("y", std::vector<double>{1.5, 2.5, 3.5, 4.5, 5.5}, "pix", "row position");
  t.add("x", std::vector<double>{0.0, 1.0 / 3.0, -2.5, 1e-300, 12345.678901234567}, "pix", "column position");
  t.add("fpfs_e1", std::vector<double>{0.01, -0.02, 0.0, 0.5, -0.5}, "", "FPFS ellipticity, component 1");
  t.add("fpfs_m00", std::vector<float>{0.1f, 1.5f, -3.25f, 1e-20f, 3.4e38f}, "arcsec-2", "flux mode m00");
  t.add("mask_value", std::vector<std::int32_t>{0, -1, 2147483647, -2147483647 - 1, 7});
  t.add("is_peak", std::vector<bool>{true, false, true, true, false}, "", "detection is a peak");
  t.header().set("PRESET", "paper", "estimator preset");
  t.header().set("SIGMA_SH", 0.52, "shapelet scale (arcsec)");
  t.header().set("NPIX", 64, "stamp size (pixels)");
  t.header().set("RENOISE", true, "noise bias correction by renoising");
  t.header().set("PIXSCALE", 0.2, "arcsec per pixel");
  try {
    io::TableWriteOptions options;
    options.overwrite = true;
    io::write_fits_table(dir + "/sample.fits", t, options);
    io::write_ecsv(dir + "/sample.ecsv", t, true);
  } catch (const core::Error& e) {
    std::cerr << "write_sample_catalogue: " << e.what() << "\n";
    return 3;
  }
  return 0;
}
