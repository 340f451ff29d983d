// Parsing of the command line's small value syntaxes, with errors that name the flag.
#pragma once

#include <array>
#include <string>
#include <string_view>
#include <vector>

namespace zc {

std::vector<std::string> Split(std::string_view s, char sep);
// The runs of non-space characters of s ("a  b\tc" → a, b, c).
std::vector<std::string> SplitWords(std::string_view s);
std::string Trim(std::string_view s);
std::string ToLower(std::string_view s);
bool EndsWith(std::string_view s, std::string_view suffix);

// "7%", "7", "0.07" are all 7 percent; returns the fraction 0..1. `what` names the flag.
double ParsePercent(std::string_view text, std::string_view what);
double ParseDouble(std::string_view text, std::string_view what);
long long ParseInt(std::string_view text, std::string_view what);
// "X,Y,Z" of positive integers / positive finite doubles.
std::array<long long, 3> ParseInt3(std::string_view text, std::string_view what);
std::array<double, 3> ParseDouble3(std::string_view text, std::string_view what);
// "WxH" of positive integers.
std::array<long long, 2> ParseSize(std::string_view text, std::string_view what);

// Natural ordering: "slice2" < "slice10".
bool NaturalLess(std::string_view a, std::string_view b);

// A number for people: at most `significant` significant digits, no trailing zeros ("12.3",
// "0.07", "1.5e+06" only where fixed notation would need more than 6 digits).
std::string FormatNumber(double v, int significant = 4);
// A fraction as a percentage for people: 0.0712 → "7.12%".
std::string FormatPercent(double fraction, int significant = 4);

}  // namespace zc
