#include "catalogue_stream.h"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cstring>
#include <sstream>

#include "file_stream.h"

namespace anacal::server {
namespace {

using Clock = std::chrono::steady_clock;

static_assert(std::endian::native == std::endian::little, "raw_le columns are copied from memory");

v1::DataType dtype_of(const io::ColumnData& d) {
  switch (d.index()) {
    case 0: return v1::DATA_TYPE_FLOAT64;
    case 1: return v1::DATA_TYPE_FLOAT32;
    case 2: return v1::DATA_TYPE_INT32;
    case 3: return v1::DATA_TYPE_INT64;
    default: return v1::DATA_TYPE_BOOL;
  }
}

// Upper bound of the encoded bytes of one value (varints: 10 bytes for negative int32/int64).
std::size_t encoded_bytes(const io::ColumnData& d, bool raw) {
  switch (d.index()) {
    case 0: return 8;
    case 1: return 4;
    case 2: return raw ? 4 : 10;
    case 3: return raw ? 8 : 10;
    default: return 1;
  }
}

void to_card(const io::HeaderCard& c, v1::HeaderCard* out) {
  out->set_key(c.key);
  out->set_comment(c.comment);
  std::visit(
      [&](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, bool>) {
          out->set_kind(v1::HeaderCard::KIND_BOOL);
          out->set_value(v ? "T" : "F");
        } else if constexpr (std::is_same_v<T, std::int64_t>) {
          out->set_kind(v1::HeaderCard::KIND_INT);
          out->set_value(std::to_string(v));
        } else if constexpr (std::is_same_v<T, double>) {
          out->set_kind(v1::HeaderCard::KIND_DOUBLE);
          std::ostringstream s;
          s.precision(17);
          s << v;
          out->set_value(s.str());
        } else {
          out->set_kind(v1::HeaderCard::KIND_STRING);
          out->set_value(v);
        }
      },
      c.value);
}

void fill_column(const io::ColumnData& data, std::size_t first, std::size_t n, bool raw, v1::Column* out) {
  std::visit(
      [&](const auto& v) {
        using T = typename std::decay_t<decltype(v)>::value_type;
        if constexpr (std::is_same_v<T, bool>) {
          if (raw) {
            std::string bytes(n, '\0');
            for (std::size_t i = 0; i < n; ++i) bytes[i] = v[first + i] ? 1 : 0;
            out->set_raw_le(std::move(bytes));
          } else {
            auto* a = out->mutable_b1()->mutable_values();
            a->Reserve(static_cast<int>(n));
            for (std::size_t i = 0; i < n; ++i) a->AddAlreadyReserved(v[first + i]);
          }
        } else if (raw) {
          out->set_raw_le(std::string(reinterpret_cast<const char*>(v.data() + first), n * sizeof(T)));
        } else {
          google::protobuf::RepeatedField<T>* a;
          if constexpr (std::is_same_v<T, double>) a = out->mutable_f8()->mutable_values();
          else if constexpr (std::is_same_v<T, float>) a = out->mutable_f4()->mutable_values();
          else if constexpr (std::is_same_v<T, std::int32_t>) a = out->mutable_i4()->mutable_values();
          else a = reinterpret_cast<google::protobuf::RepeatedField<T>*>(out->mutable_i8()->mutable_values());
          a->Resize(static_cast<int>(n), T{});
          std::memcpy(a->mutable_data(), v.data() + first, n * sizeof(T));
        }
      },
      data);
}

// Columnar batches of at most output.batch_bytes (and half the message limit); a progress event
// every 500 ms.
bool stream_batches(const io::Table& table, const v1::OutputOptions& output, const CatalogueStreamLimits& limits,
                    const MeasureEventEmit& emit, const StreamProgress& progress, const std::stop_token& stop) {
  const std::size_t rows = table.num_rows();
  const bool raw = output.raw_columns();
  const std::int64_t chunk = limits.chunk_bytes;
  std::int64_t target = output.batch_bytes() > 0 ? std::min<std::int64_t>(output.batch_bytes(), chunk) : chunk;
  target = std::min<std::int64_t>(target, limits.max_message_bytes / 2);
  std::size_t row_bytes = 0;
  for (const auto& c : table.columns()) row_bytes += encoded_bytes(c.data, raw);
  const std::size_t overhead = 64 + 16 * table.columns().size();
  const std::size_t per_batch =
      std::max<std::size_t>(1, (static_cast<std::size_t>(target) > overhead ? static_cast<std::size_t>(target) - overhead : 1) /
                                   std::max<std::size_t>(1, row_bytes));
  auto last_progress = Clock::now();
  for (std::size_t first = 0; first < rows; first += per_batch) {
    if (stop.stop_requested()) return false;
    const std::size_t n = std::min(per_batch, rows - first);
    v1::MeasureEvent e;
    auto* b = e.mutable_batch();
    b->set_name("catalog");
    b->set_first_row(static_cast<std::int64_t>(first));
    b->set_n_rows(static_cast<std::int32_t>(n));
    for (const auto& c : table.columns()) fill_column(c.data, first, n, raw, b->add_columns());
    if (!emit(e)) return false;
    if (Clock::now() - last_progress >= std::chrono::milliseconds(500)) {
      progress(static_cast<std::int64_t>(first + n), static_cast<std::int64_t>(rows));
      last_progress = Clock::now();
    }
  }
  return true;
}

}  // namespace

v1::MeasureEvent catalogue_schema_event(const io::Table& table) {
  v1::MeasureEvent e;
  auto* schema = e.mutable_schema();
  schema->set_name("catalog");
  schema->set_total_rows(static_cast<std::int64_t>(table.num_rows()));
  for (const auto& c : table.columns()) {
    auto* cs = schema->add_columns();
    cs->set_name(c.name);
    cs->set_dtype(dtype_of(c.data));
    cs->set_unit(c.unit);
    cs->set_description(c.description);
  }
  // The cards the FITS writer adds belong to the catalogue's provenance too, so column clients
  // see the same header as FITS readers.
  io::Header header = table.header();
  io::add_standard_cards(header);
  for (const auto& card : header.cards()) to_card(card, schema->add_header());
  return e;
}

bool stream_catalogue(const io::Table& table, const v1::OutputOptions& output, const std::string& file_name,
                      const CatalogueStreamLimits& limits, const MeasureEventEmit& emit, const StreamProgress& progress,
                      std::stop_token stop) {
  const v1::OutputFormat format = output.format();
  if (format != v1::OUTPUT_FORMAT_FITS && format != v1::OUTPUT_FORMAT_ECSV)
    return stream_batches(table, output, limits, emit, progress, stop);
  // The file the CLI would write, built in memory: nothing of it touches the server's disk.
  const std::string bytes = format == v1::OUTPUT_FORMAT_ECSV ? io::ecsv_bytes(table, file_name)
                                                             : io::fits_table_bytes(table, {}, file_name);
  return stream_bytes(
      bytes, "catalog", file_name, static_cast<std::size_t>(limits.chunk_bytes),
      [&emit](const v1::FileChunk& chunk) {
        v1::MeasureEvent e;
        *e.mutable_file() = chunk;
        return emit(e);
      },
      std::move(stop));
}

}  // namespace anacal::server
