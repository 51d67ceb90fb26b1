#pragma once
// Doubles as text, in the two forms the outputs use (catalogue headers, CSV/JSON files, settings,
// messages). One definition each, so a file never changes its digits by which helper wrote it.
#include <string>

namespace anacal::core {

// The shortest text that reads back to the same double (std::to_chars): "0.1", "1e+16", "nan",
// "-inf".
std::string format_shortest(double v);

// printf's "%.<digits>g" (what an ostream with precision(digits) writes): "0.59574", "1e-07".
std::string format_significant(double v, int digits);

}  // namespace anacal::core
