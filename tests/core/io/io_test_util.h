#pragma once
// Shared helpers for the core/io tests: a temporary directory, raw CFITSIO writers for inputs the
// library itself never writes, and error matchers.
#include <fitsio.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "anacal/core/error.h"
#include "temp_dir.h"

namespace anacal::io::testing {

// A fresh directory per test (tests/support/temp_dir.h).
using anacal::testing::TempDir;

inline std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}
inline void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// Raw CFITSIO writing: `fill` runs with the file open; status errors fail the test.
inline void write_raw_fits(const std::string& path, const std::function<void(fitsfile*, int*)>& fill) {
  fitsfile* f = nullptr;
  int status = 0;
  fits_create_diskfile(&f, path.c_str(), &status);
  ASSERT_EQ(status, 0) << "cannot create " << path;
  fill(f, &status);
  int close_status = 0;
  fits_close_file(f, &close_status);
  ASSERT_EQ(status, 0) << "CFITSIO error writing " << path;
  ASSERT_EQ(close_status, 0);
}

// Runs `fn`, expecting a core::Error with `code` whose message contains every one of `parts`.
template <typename Fn>
void expect_error(Fn&& fn, core::ErrorCode code, const std::vector<std::string>& parts) {
  try {
    fn();
    ADD_FAILURE() << "expected an error with code " << core::to_string(code);
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), code) << "message: " << e.what();
    for (const auto& p : parts) EXPECT_NE(std::string(e.what()).find(p), std::string::npos)
        << "message '" << e.what() << "' lacks '" << p << "'";
  }
}

// fitsverify -q on `path` when the tool is installed; returns false (with a skip note) if not.
inline bool fitsverify_available() { return std::system("command -v fitsverify >/dev/null 2>&1") == 0; }
inline void expect_fitsverify_ok(const std::string& path) {
  const std::string out = path + ".fitsverify.txt";
  const std::string cmd = "fitsverify -q '" + path + "' > '" + out + "' 2>&1";
  const int rc = std::system(cmd.c_str());
  const std::string text = read_bytes(out);
  std::filesystem::remove(out);
  EXPECT_EQ(rc, 0) << text;
  EXPECT_NE(text.find("verification OK"), std::string::npos) << text;
}

}  // namespace anacal::io::testing
