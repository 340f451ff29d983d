#include "common/volume/orientation.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>

#include "common/util/check.h"
#include "common/util/strings.h"

namespace zc::volume {
namespace {

std::string Upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

double At(const Affine& m, int row, int col) {
  return m[static_cast<size_t>(row * 4 + col)];
}

std::string Num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", x);
  return buf;
}

}  // namespace

const char* OrientationSourceName(OrientationSource source) {
  switch (source) {
    case OrientationSource::kNone:
      return "none";
    case OrientationSource::kSform:
      return "sform";
    case OrientationSource::kQform:
      return "qform";
    case OrientationSource::kPixdim:
      return "pixdim";
    case OrientationSource::kNrrdSpace:
      return "space directions";
    case OrientationSource::kDicom:
      return "DICOM IOP/IPP";
    case OrientationSource::kMetaImage:
      return "MetaImage TransformMatrix";
    case OrientationSource::kFlag:
      return "--orientation";
    case OrientationSource::kSidecar:
      return "sidecar";
  }
  return "?";
}

Affine IndexAffine(const std::array<double, 3>& spacing) {
  Affine m{};
  for (int a = 0; a < 3; ++a) {
    m[static_cast<size_t>(a * 4 + a)] = spacing[a];
    m[static_cast<size_t>(a * 4 + 3)] = 0.5 * spacing[a];
  }
  m[15] = 1.0;
  return m;
}

Affine AffineFromLetters(const std::string& letters, const std::array<double, 3>& spacing,
                         const std::string& what) {
  const std::string code = Upper(Trim(letters));
  auto bad = [&]() {
    throw Error(what + ": '" + letters +
                "' is not an orientation (three letters, one of R/L, A/P and S/I each, e.g. "
                "RAS, LPS, ASR)");
  };
  if (code.size() != 3) bad();
  Affine m{};
  bool used[3] = {false, false, false};
  for (int col = 0; col < 3; ++col) {
    int row = -1;
    double sign = 1.0;
    switch (code[static_cast<size_t>(col)]) {
      case 'R':
        row = 0;
        break;
      case 'L':
        row = 0, sign = -1.0;
        break;
      case 'A':
        row = 1;
        break;
      case 'P':
        row = 1, sign = -1.0;
        break;
      case 'S':
        row = 2;
        break;
      case 'I':
        row = 2, sign = -1.0;
        break;
      default:
        bad();
    }
    if (used[row]) bad();
    used[row] = true;
    m[static_cast<size_t>(row * 4 + col)] = sign * spacing[col];
  }
  for (int row = 0; row < 3; ++row) {
    double p0 = 0;
    for (int col = 0; col < 3; ++col) p0 += 0.5 * At(m, row, col);
    m[static_cast<size_t>(row * 4 + 3)] = p0;
  }
  m[15] = 1.0;
  return m;
}

std::string OrientationLetters(const Affine& m) {
  // Normalized columns; the permutation and signs maximizing the trace of Pᵀ·R (as
  // nifti_dmat44_to_orientation does: the closest signed permutation to the rotation).
  double r[3][3];
  for (int col = 0; col < 3; ++col) {
    double len = 0;
    for (int row = 0; row < 3; ++row) len += At(m, row, col) * At(m, row, col);
    len = std::sqrt(len);
    for (int row = 0; row < 3; ++row) r[row][col] = len > 0 ? At(m, row, col) / len : 0.0;
  }
  static constexpr int kPerms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2},
                                       {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  double best = -1e300;
  int best_perm = 0;
  for (int p = 0; p < 6; ++p) {
    double score = 0;
    for (int col = 0; col < 3; ++col) score += std::fabs(r[kPerms[p][col]][col]);
    if (score > best) {
      best = score;
      best_perm = p;
    }
  }
  static constexpr char kPos[3] = {'R', 'A', 'S'}, kNeg[3] = {'L', 'P', 'I'};
  std::string out(3, '?');
  for (int col = 0; col < 3; ++col) {
    const int row = kPerms[best_perm][col];
    out[static_cast<size_t>(col)] = r[row][col] >= 0 ? kPos[row] : kNeg[row];
  }
  return out;
}

std::array<double, 3> ColumnLengths(const Affine& m) {
  std::array<double, 3> s{};
  for (int col = 0; col < 3; ++col) {
    double len = 0;
    for (int row = 0; row < 3; ++row) len += At(m, row, col) * At(m, row, col);
    s[col] = std::sqrt(len);
  }
  return s;
}

void CheckAffine(const Affine& m, const std::string& where) {
  for (double x : m)
    if (!std::isfinite(x))
      throw Error(where + ": the index-to-world affine has a non-finite entry (" + FormatAffine(m) +
                  ")");
  if (m[12] != 0 || m[13] != 0 || m[14] != 0 || m[15] != 1)
    throw Error(where + ": the index-to-world affine's last row must be 0 0 0 1");
  for (int col = 0; col < 3; ++col)
    for (int row = 0; row < 3; ++row)
      if (std::fabs(At(m, row, col)) > kMaxSpacing)  // before its length could overflow
        throw Error(where + ": spacing " + Num(std::fabs(At(m, row, col))) +
                    " or more along index axis " + std::to_string(col) + " is outside " +
                    Num(kMinSpacing) + ".." + Num(kMaxSpacing) + " mm");
  const std::array<double, 3> s = ColumnLengths(m);
  for (int col = 0; col < 3; ++col)
    if (!(s[col] > 0) && (At(m, 0, col) != 0 || At(m, 1, col) != 0 || At(m, 2, col) != 0))
      throw Error(where + ": spacing along index axis " + std::to_string(col) + " is below " +
                  Num(kMinSpacing) + " mm");
  for (int col = 0; col < 3; ++col)
    if (!(s[col] > 0))
      throw Error(where + ": the index-to-world affine's column " + std::to_string(col) +
                  " is zero (no spacing along index axis " + std::to_string(col) + ")");
  // Bounds far beyond any scanner or simulation grid, so that every position, extent and ray
  // length the renderer derives stays finite and every ray's sample count stays countable.
  for (int col = 0; col < 3; ++col)
    if (s[col] < kMinSpacing || s[col] > kMaxSpacing)
      throw Error(where + ": spacing " + Num(s[col]) + " along index axis " + std::to_string(col) +
                  " is outside " + Num(kMinSpacing) + ".." + Num(kMaxSpacing) + " mm");
  const double smallest = std::min({s[0], s[1], s[2]}), largest = std::max({s[0], s[1], s[2]});
  if (largest > kMaxAnisotropy * smallest)
    throw Error(where + ": spacings " + Num(s[0]) + ", " + Num(s[1]) + ", " + Num(s[2]) +
                " differ by more than a factor of " + Num(kMaxAnisotropy));
  for (int row = 0; row < 3; ++row)
    if (std::fabs(At(m, row, 3)) > kMaxOrigin)
      throw Error(where + ": the origin " + Num(At(m, row, 3)) + " mm along world axis " +
                  std::to_string(row) + " is beyond ±" + Num(kMaxOrigin) + " mm");
  for (int a = 0; a < 3; ++a)
    for (int b = a + 1; b < 3; ++b) {
      double dot = 0;
      for (int row = 0; row < 3; ++row) dot += At(m, row, a) * At(m, row, b);
      const double cosine = dot / (s[a] * s[b]);
      if (std::fabs(cosine) > 1e-3) {
        const double degrees = std::acos(std::clamp(cosine, -1.0, 1.0)) * 180.0 / 3.14159265358979;
        throw Error(where + ": the index-to-world affine is sheared: index axes " +
                    std::to_string(a) + " and " + std::to_string(b) + " are " + Num(degrees) +
                    " degrees apart, not 90 (a tilted or skewed acquisition; resample it to an "
                    "orthogonal grid first). Affine: " +
                    FormatAffine(m));
      }
    }
}

Affine LpsToRas(const Affine& lps) {
  Affine m = lps;
  for (int col = 0; col < 4; ++col) {
    m[static_cast<size_t>(col)] = -m[static_cast<size_t>(col)];
    m[static_cast<size_t>(4 + col)] = -m[static_cast<size_t>(4 + col)];
  }
  return m;
}

std::string FormatAffine(const Affine& m) {
  std::string out;
  for (int row = 0; row < 3; ++row) {
    if (row) out += "; ";
    for (int col = 0; col < 4; ++col) out += (col ? " " : "") + Num(At(m, row, col) + 0.0);
  }
  return out;
}

}  // namespace zc::volume
