#pragma once
// A catalogue as MeasureImage streams it (daemon contract "Catalogue streaming"): the schema
// event with the header the FITS writer adds, then either the bytes of the FITS or ECSV file the
// CLI would write, built in memory (io::fits_table_bytes / ecsv_bytes) and cut by stream_bytes(),
// or columnar batches within output.batch_bytes and half the message limit.
#include <cstdint>
#include <functional>
#include <stop_token>
#include <string>

#include "anacal/io/table.h"
#include "anacal/v1/measure.pb.h"

namespace anacal::server {

// Writes one event (the caller sets request_id); false when the client is gone or the call stopped.
using MeasureEventEmit = std::function<bool(v1::MeasureEvent& event)>;
// A "stream" progress event: rows sent of rows.
using StreamProgress = std::function<void(std::int64_t rows_sent, std::int64_t rows)>;

struct CatalogueStreamLimits {
  std::int64_t chunk_bytes = 0;        // FileChunk size and the batch ceiling
  std::int64_t max_message_bytes = 0;  // a batch stays within half of it
};

// The schema event: columns, dtypes, units, descriptions and the header cards with the standard
// cards (ORIGIN, versions, PIXCONV, XAXIS, YAXIS, SHEARCON) a FITS reader sees.
v1::MeasureEvent catalogue_schema_event(const io::Table& table);

// The file bytes (output.format FITS or ECSV, named `file_name`) or the batches (any other
// format) after the schema. Returns false when `emit` refused an event or `stop` tripped.
bool stream_catalogue(const io::Table& table, const v1::OutputOptions& output, const std::string& file_name,
                      const CatalogueStreamLimits& limits, const MeasureEventEmit& emit, const StreamProgress& progress,
                      std::stop_token stop);

}  // namespace anacal::server
