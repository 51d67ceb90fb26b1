#pragma once
// Private checks shared by the FITS and ECSV catalogue writers.
#include <string>

#include "anacal/io/table.h"

namespace anacal::io::detail {

// Non-empty, valid names (letters, digits, '_'), equal lengths, ASCII units and descriptions.
void validate_for_writing(const Table& table, const std::string& path);

}  // namespace anacal::io::detail
