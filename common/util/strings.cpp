#include "common/util/strings.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdlib>

#include "common/util/check.h"

namespace zc {

std::vector<std::string> Split(std::string_view s, char sep) {
  std::vector<std::string> out;
  size_t start = 0;
  while (true) {
    const size_t pos = s.find(sep, start);
    out.emplace_back(s.substr(start, pos == std::string_view::npos ? s.npos : pos - start));
    if (pos == std::string_view::npos) break;
    start = pos + 1;
  }
  return out;
}

std::vector<std::string> SplitWords(std::string_view s) {
  std::vector<std::string> out;
  std::string cur;
  for (char ch : s) {
    if (std::isspace(static_cast<unsigned char>(ch))) {
      if (!cur.empty()) out.push_back(cur);
      cur.clear();
    } else {
      cur.push_back(ch);
    }
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

std::string Trim(std::string_view s) {
  size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return std::string(s.substr(b, e - b));
}

std::string ToLower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

bool EndsWith(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

double ParseDouble(std::string_view text, std::string_view what) {
  const std::string t = Trim(text);
  char* end = nullptr;
  const double v = std::strtod(t.c_str(), &end);
  if (t.empty() || end != t.c_str() + t.size() || !std::isfinite(v))
    throw Error(std::string(what) + ": '" + std::string(text) + "' is not a finite number");
  return v;
}

long long ParseInt(std::string_view text, std::string_view what) {
  const std::string t = Trim(text);
  long long v = 0;
  auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (t.empty() || ec != std::errc() || p != t.data() + t.size())
    throw Error(std::string(what) + ": '" + std::string(text) + "' is not an integer");
  return v;
}

double ParsePercent(std::string_view text, std::string_view what) {
  std::string t = Trim(text);
  double v;
  if (!t.empty() && t.back() == '%') {
    t.pop_back();
    v = ParseDouble(t, what) / 100.0;
  } else {
    v = ParseDouble(t, what);
    if (v > 1.0) v /= 100.0;  // "7" means 7%; "0.07" is already a fraction
  }
  if (v < 0.0 || v > 1.0)
    throw Error(std::string(what) + ": '" + std::string(text) + "' is outside 0%..100%");
  return v;
}

std::array<long long, 3> ParseInt3(std::string_view text, std::string_view what) {
  auto parts = Split(text, ',');
  if (parts.size() != 3)
    throw Error(std::string(what) + ": expected X,Y,Z, got '" + std::string(text) + "'");
  std::array<long long, 3> out{};
  for (int i = 0; i < 3; ++i) {
    out[i] = ParseInt(parts[i], what);
    if (out[i] <= 0)
      throw Error(std::string(what) + ": every value must be positive, got '" + std::string(text) +
                  "'");
  }
  return out;
}

std::array<double, 3> ParseDouble3(std::string_view text, std::string_view what) {
  auto parts = Split(text, ',');
  if (parts.size() != 3)
    throw Error(std::string(what) + ": expected three comma-separated numbers, got '" +
                std::string(text) + "'");
  std::array<double, 3> out{};
  for (int i = 0; i < 3; ++i) out[i] = ParseDouble(parts[i], what);
  return out;
}

std::array<long long, 2> ParseSize(std::string_view text, std::string_view what) {
  auto parts = Split(ToLower(text), 'x');
  if (parts.size() != 2)
    throw Error(std::string(what) + ": expected WxH, got '" + std::string(text) + "'");
  std::array<long long, 2> out{ParseInt(parts[0], what), ParseInt(parts[1], what)};
  if (out[0] <= 0 || out[1] <= 0)
    throw Error(std::string(what) + ": width and height must be positive, got '" +
                std::string(text) + "'");
  return out;
}

std::string FormatNumber(double v, int significant) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", significant, v);
  return buf;
}

std::string FormatPercent(double fraction, int significant) {
  return FormatNumber(fraction * 100.0, significant) + "%";
}

bool NaturalLess(std::string_view a, std::string_view b) {
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) &&
        std::isdigit(static_cast<unsigned char>(b[j]))) {
      size_t i2 = i, j2 = j;
      while (i2 < a.size() && a[i2] == '0') ++i2;
      while (j2 < b.size() && b[j2] == '0') ++j2;
      size_t ie = i2, je = j2;
      while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
      while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
      if (ie - i2 != je - j2) return ie - i2 < je - j2;
      const int c = a.substr(i2, ie - i2).compare(b.substr(j2, je - j2));
      if (c != 0) return c < 0;
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

}  // namespace zc
