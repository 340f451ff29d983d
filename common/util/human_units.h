// Numbers for people: at most three significant digits and a unit prefix, as listings print
// them ("12.3 M", "44.1 MB", "1.2 s"). JSON keeps the exact values.
#pragma once

#include <string>

namespace zc {

// SI prefixes k, M, G, T, P: 24386887.8 → "24.4 M", 950 → "950", 0.5 → "0.5".
std::string FormatSi(double value);
// Bytes with decimal prefixes: 44123456 → "44.1 MB", 512 → "512 B".
std::string FormatBytes(double bytes);
// A duration: 0.0123 → "12.3 ms", 1.234 → "1.23 s", 252 → "4 min 12 s", 7500 → "2 h 5 min".
std::string FormatDuration(double seconds);

}  // namespace zc
