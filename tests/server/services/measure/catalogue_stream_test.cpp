// MeasureImage's streamed catalogue: built in memory (no file on the server's disk) and cut into
// FileChunks by the same routine as SimulationService's stream_file().
#include <gtest/gtest.h>

#include <fstream>

#include "anacal/core/sha256.h"
#include "anacal/io/table.h"
#include "file_stream.h"
#include "measure_test_support.h"

namespace anacal::server::testing {
namespace {

using ::testing::_;
using ::testing::Return;
namespace fs = std::filesystem;

pipeline::MeasureOutcome outcome_with_rows(std::size_t rows) {
  pipeline::MeasureOutcome out;
  std::vector<double> x(rows);
  std::vector<std::int64_t> id(rows);
  for (std::size_t i = 0; i < rows; ++i) {
    x[i] = 0.25 * static_cast<double>(i);
    id[i] = static_cast<std::int64_t>(i);
  }
  out.catalogue.add("x", x, "pix", "column");
  out.catalogue.add("id", id);
  out.nx = 64;
  out.ny = 32;
  return out;
}

v1::MeasureImageRequest fits_request(const fs::path& image, v1::OutputFormat format) {
  v1::MeasureImageRequest req;
  req.set_request_id("r1");
  req.mutable_image()->set_server_path(image.string());
  req.mutable_output()->set_format(format);
  return req;
}

std::vector<std::string> spool_files(const fs::path& spool) {
  std::vector<std::string> files;
  for (const auto& f : fs::directory_iterator(spool))
    if (f.path().filename() != ".anacald-spool.lock") files.push_back(f.path().filename().string());
  return files;
}

// A streamed FITS or ECSV catalogue needs nothing of the server's disk: with the spool directory
// gone the measurement still streams the whole file. The former handler wrote the catalogue to a
// temporary file in the spool and read it back, so this call failed there.
TEST(CatalogueStream, StreamedCatalogueNeedsNoSpoolFile) {
  auto core = std::make_shared<MockCore>();
  TestServer ts(core, [](ServiceEnv& env) { env.limits.chunk_bytes = 8192; });
  const fs::path img = ts.root() / "img.fits";
  std::ofstream(img) << "x";
  const auto outcome = outcome_with_rows(3000);
  EXPECT_CALL(*core, measure(_)).WillRepeatedly(Return(outcome));
  fs::remove_all(ts.env.spool_dir);
  for (const auto format : {v1::OUTPUT_FORMAT_FITS, v1::OUTPUT_FORMAT_ECSV}) {
    const Events ev = measure(*ts.stub(), fits_request(img, format));
    ASSERT_TRUE(ev.status.ok()) << ev.status.error_message();
    std::string bytes, sha;
    for (const auto& e : ev.all)
      if (e.has_file()) {
        bytes += e.file().data();
        if (e.file().last()) sha = e.file().sha256();
      }
    EXPECT_EQ(sha, core::sha256_hex(bytes));
    if (format == v1::OUTPUT_FORMAT_FITS) {
      const fs::path got = ts.dir.path() / "got.fits";
      std::ofstream(got, std::ios::binary) << bytes;
      EXPECT_EQ(io::read_fits_table(got.string()).as_double("x"), outcome.catalogue.as_double("x"));
    }
  }
}

// While the catalogue's chunks arrive the spool holds no file of this call.
TEST(CatalogueStream, NoCatalogueTempFileInTheSpoolWhileStreaming) {
  auto core = std::make_shared<MockCore>();
  TestServer ts(core, [](ServiceEnv& env) { env.limits.chunk_bytes = 8192; });
  const fs::path img = ts.root() / "img.fits";
  std::ofstream(img) << "x";
  EXPECT_CALL(*core, measure(_)).WillRepeatedly(Return(outcome_with_rows(20000)));
  grpc::ClientContext ctx;
  auto stub = ts.stub();
  auto reader = stub->MeasureImage(&ctx, fits_request(img, v1::OUTPUT_FORMAT_FITS));
  int chunks = 0;
  for (v1::MeasureEvent e; reader->Read(&e);) {
    if (!e.has_file()) continue;
    if (chunks++ == 0) {
      EXPECT_EQ(spool_files(ts.env.spool_dir), std::vector<std::string>{});
    }
  }
  EXPECT_TRUE(reader->Finish().ok());
  EXPECT_GT(chunks, 1);
}

// Every byte of the streamed FITS/ECSV catalogue is the file `anacal-cli measure --local` writes
// for the same table. DATE and the CHECKSUM comments carry the second, so a comparison counts only
// when two local writes around the call agree (the same second); a tick retries.
TEST(CatalogueStream, StreamedBytesAreTheLocalWritersBytes) {
  auto core = std::make_shared<MockCore>();
  TestServer ts(core, [](ServiceEnv& env) { env.limits.chunk_bytes = 8192; });
  const fs::path img = ts.root() / "img.fits";
  std::ofstream(img) << "x";
  const auto outcome = outcome_with_rows(2500);
  EXPECT_CALL(*core, measure(_)).WillRepeatedly(Return(outcome));
  for (const auto format : {v1::OUTPUT_FORMAT_FITS, v1::OUTPUT_FORMAT_ECSV}) {
    const fs::path local = ts.dir.path() / (format == v1::OUTPUT_FORMAT_FITS ? "local.fits" : "local.ecsv");
    const auto write_local = [&] {
      if (format == v1::OUTPUT_FORMAT_FITS) {
        io::TableWriteOptions wo;
        wo.overwrite = true;
        io::write_fits_table(local.string(), outcome.catalogue, wo);
      } else {
        io::write_ecsv(local.string(), outcome.catalogue, true);
      }
      return read_bytes(local);
    };
    bool compared = false;
    for (int attempt = 0; attempt < 5 && !compared; ++attempt) {
      const std::string before = write_local();
      const Events ev = measure(*ts.stub(), fits_request(img, format));
      ASSERT_TRUE(ev.status.ok()) << ev.status.error_message();
      std::string bytes;
      for (const auto& e : ev.all)
        if (e.has_file()) bytes += e.file().data();
      if (write_local() != before) continue;
      EXPECT_EQ(bytes.size(), before.size());
      EXPECT_TRUE(bytes == before);
      compared = true;
    }
    EXPECT_TRUE(compared) << "the second ticked during every attempt";
  }
}

// stream_bytes() and stream_file() give the same chunks: empty data, a partial last chunk, and a
// size that is a whole number of chunks (the last full chunk carries the digest).
TEST(CatalogueStream, BytesAndFileGiveTheSameChunks) {
  TempDir dir;
  for (const std::size_t size : {std::size_t{0}, std::size_t{10}, std::size_t{4096}, std::size_t{3 * 1024 + 5}}) {
    std::string data(size, '\0');
    for (std::size_t i = 0; i < size; ++i) data[i] = static_cast<char>(i * 7);
    const fs::path path = dir.path() / "f.bin";
    std::ofstream(path, std::ios::binary) << data;
    std::vector<std::string> from_file, from_bytes;
    const auto collect = [](std::vector<std::string>& out) {
      return [&out](const v1::FileChunk& c) {
        out.push_back(c.SerializeAsString());
        return true;
      };
    };
    EXPECT_TRUE(stream_file(path.string(), "catalog", "f.fits", 1024, collect(from_file)));
    EXPECT_TRUE(stream_bytes(data, "catalog", "f.fits", 1024, collect(from_bytes)));
    EXPECT_EQ(from_bytes, from_file) << size;
    EXPECT_EQ(from_bytes.size(), std::max<std::size_t>(1, (size + 1023) / 1024)) << size;
  }
}

}  // namespace
}  // namespace anacal::server::testing
