// DESIGN §3's patient space end to end: the same anatomy stored in different index orders and
// affines renders the same image for every named view, and the patient's right lands on the
// image's left in the anterior view.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <numbers>
#include <string>
#include <vector>

#include "common/render/frame_renderer.h"
#include "common/render/ray_caster.h"
#include "common/util/check.h"
#include "common/volume/io.h"
#include "common/volume/orientation.h"

namespace zc::render {
namespace {

using volume::Affine;
using volume::Volume;

// A smooth head-like phantom in RAS millimetres around the origin, well inside every storage's
// box: a soft ellipsoid, a nose (anterior), a crown (superior) and a bright marker on the
// patient's right (+x).
double Anatomy(const Vec3d& q) {
  const Vec3d p = q * 2.0;
  auto blob = [&](Vec3d c, Vec3d r) {
    const Vec3d d{(p.x - c.x) / r.x, (p.y - c.y) / r.y, (p.z - c.z) / r.z};
    return std::exp(-Dot(d, d));
  };
  return 90 * blob({0, 0, 0}, {9, 11, 10}) + 60 * blob({0, 11, -1}, {3, 4, 3}) +
         50 * blob({0, -2, 10}, {5, 5, 3}) + 160 * blob({8, 0, 2}, {3, 3, 3});
}

// The voxel centres of storage `m` (dims n) sample the anatomy.
Volume Store(std::array<int64_t, 3> n, const Affine& m, double (*f)(const Vec3d&) = Anatomy) {
  Volume v;
  v.source = "phantom";
  v.dims = n;
  v.type = volume::VoxelType::kF32;
  v.data.resize(v.ByteSize());
  const WorldFrame frame(n, m);
  float* out = reinterpret_cast<float*>(v.data.data());
  for (int64_t k = 0; k < n[2]; ++k)
    for (int64_t j = 0; j < n[1]; ++j)
      for (int64_t i = 0; i < n[0]; ++i)
        out[v.Index(i, j, k)] = static_cast<float>(f(frame.ToWorld(
            {static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)})));
  volume::SetOrientation(v, m, volume::OrientationSource::kFlag);
  return v;
}

// The RAS storage: dims n, spacing s, centred on the origin.
Affine RasAffine(std::array<int64_t, 3> n, std::array<double, 3> s) {
  Affine m{};
  for (int a = 0; a < 3; ++a) {
    m[a * 4 + a] = s[a];
    m[a * 4 + 3] = -0.5 * s[a] * static_cast<double>(n[a] - 1);
  }
  m[15] = 1;
  return m;
}

// Storage q' of the same grid with q = P·q' + t: index axis c of q' is axis perm[c] of q,
// reversed when flip[c]. Returns the new dims and affine A·P, A·t + p0 (same voxel centres).
std::pair<std::array<int64_t, 3>, Affine> Restore(std::array<int64_t, 3> n, const Affine& m,
                                                  std::array<int, 3> perm,
                                                  std::array<bool, 3> flip) {
  std::array<int64_t, 3> n2{};
  Affine out{};
  out[15] = 1;
  for (int r = 0; r < 3; ++r) out[r * 4 + 3] = m[r * 4 + 3];
  for (int c = 0; c < 3; ++c) {
    const int a = perm[c];
    n2[c] = n[a];
    const double sign = flip[c] ? -1.0 : 1.0;
    for (int r = 0; r < 3; ++r) {
      out[r * 4 + c] = sign * m[r * 4 + a];
      if (flip[c]) out[r * 4 + 3] += m[r * 4 + a] * static_cast<double>(n[a] - 1);
    }
  }
  return {n2, out};
}

RenderRequest Request(const std::string& view) {
  RenderRequest r;
  r.width = r.height = 72;
  ApplyView(view, &r.camera);
  r.tf = TransferFunction({{20, 0.9, 0.6, 0.4, 0.0}, {160, 1.0, 0.9, 0.8, 0.25}}, {});
  r.ert = 1.0;
  return r;
}

std::vector<float> Image(const Volume& v, const RenderRequest& req) {
  const DenseSource source(v);
  const Scene scene(source, req);
  FrameOptions o;
  o.threads = 2;
  const Frame f = RenderFrame(scene, o);
  return std::vector<float>(f.pixels.begin(), f.pixels.end());
}

double Psnr(const std::vector<float>& a, const std::vector<float>& b) {
  double se = 0;
  for (size_t i = 0; i < a.size(); ++i) se += (a[i] - b[i]) * (a[i] - b[i]);
  if (se == 0) return INFINITY;
  return 10 * std::log10(1.0 / (se / static_cast<double>(a.size())));
}

double MaxDiff(const std::vector<float>& a, const std::vector<float>& b) {
  double d = 0;
  for (size_t i = 0; i < a.size(); ++i) d = std::max(d, std::fabs(double(a[i]) - b[i]));
  return d;
}

const std::array<int64_t, 3> kDims{40, 48, 44};
const std::array<double, 3> kSpacing{0.75, 0.6, 0.675};

TEST(PatientSpace, EveryStorageRendersTheSameImagePerView) {
  const Affine ras = RasAffine(kDims, kSpacing);
  const Volume reference = Store(kDims, ras);
  struct Storage {
    const char* name;
    std::array<int, 3> perm;
    std::array<bool, 3> flip;
  };
  const Storage storages[] = {{"LAS", {0, 1, 2}, {true, false, false}},
                              {"LPS", {0, 1, 2}, {true, true, false}},
                              {"ASR", {1, 2, 0}, {false, false, false}},
                              {"PIL", {1, 2, 0}, {true, true, true}}};
  // Oblique: the grid rotated 20° about z around the same centre.
  const double t = 20 * std::numbers::pi / 180;
  Affine oblique = ras;
  for (int c = 0; c < 3; ++c) {
    const double x = ras[c], y = ras[4 + c];
    oblique[c] = std::cos(t) * x - std::sin(t) * y;
    oblique[4 + c] = std::sin(t) * x + std::cos(t) * y;
  }
  {
    const double x = ras[3], y = ras[7];
    oblique[3] = std::cos(t) * x - std::sin(t) * y;
    oblique[7] = std::sin(t) * x + std::cos(t) * y;
  }
  const Volume tilted = Store(kDims, oblique);
  for (const NamedView& view : NamedViews()) {
    SCOPED_TRACE(view.name);
    const RenderRequest req = Request(view.name);
    const std::vector<float> want = Image(reference, req);
    double energy = 0;
    for (float x : want) energy += x;
    ASSERT_GT(energy, 50.0) << "the phantom must be visible";
    for (const Storage& s : storages) {
      SCOPED_TRACE(s.name);
      const auto [n2, m2] = Restore(kDims, ras, s.perm, s.flip);
      EXPECT_EQ(volume::OrientationLetters(m2), s.name);
      const Volume stored = Store(n2, m2);
      const std::vector<float> got = Image(stored, req);
      EXPECT_GE(Psnr(want, got), 50.0);
      std::printf("%s %s: PSNR %.1f dB, max difference %.2g\n", view.name, s.name, Psnr(want, got),
                  MaxDiff(want, got));
      // The same voxel centres and values: rounding of A⁻¹ is all that differs.
      EXPECT_LE(MaxDiff(want, got), 1e-5);
    }
    const std::vector<float> oblique_image = Image(tilted, req);
    EXPECT_GE(Psnr(want, oblique_image), 50.0) << "oblique 20 degrees";
    std::printf("%s oblique 20 degrees: PSNR %.1f dB, max difference %.2g\n", view.name,
                Psnr(want, oblique_image), MaxDiff(want, oblique_image));
  }
}

// Centre of mass of the image's brightness above `floor` along x, in [0, 1].
double BrightColumn(const std::vector<float>& rgb, int w, int h, float floor) {
  double sum = 0, mx = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float v = rgb[(static_cast<size_t>(y) * w + x) * 3];
      if (v <= floor) continue;
      sum += v;
      mx += v * (x + 0.5) / w;
    }
  return sum > 0 ? mx / sum : -1;
}

double MarkerOnly(const Vec3d& p) {
  const Vec3d d{(p.x - 6) / 2.5, p.y / 2.5, p.z / 2.5};
  return 200 * std::exp(-Dot(d, d));
}

TEST(PatientSpace, PatientsRightIsOnTheImagesLeftFromTheFront) {
  const Affine ras = RasAffine(kDims, kSpacing);
  for (const char* storage : {"RAS", "LAS", "LPS"}) {
    SCOPED_TRACE(storage);
    const std::array<bool, 3> flip{storage[0] == 'L', storage[1] == 'P', false};
    const auto [n2, m2] = Restore(kDims, ras, {0, 1, 2}, flip);
    const Volume v = Store(n2, m2, MarkerOnly);
    const double anterior = BrightColumn(Image(v, Request("anterior")), 72, 72, 0.05f);
    const double posterior = BrightColumn(Image(v, Request("posterior")), 72, 72, 0.05f);
    const double superior = BrightColumn(Image(v, Request("superior")), 72, 72, 0.05f);
    EXPECT_GT(anterior, 0);
    EXPECT_LT(anterior, 0.4) << "anterior view: the patient's right on the image's left";
    EXPECT_GT(posterior, 0.6) << "posterior view: the patient's right on the image's right";
    EXPECT_GT(superior, 0.6) << "superior view: the patient's right on the image's right";
  }
}

TEST(PatientSpace, UnorientedVolumeReadsIndexAxesAsRas) {
  // No orientation: A = diag(s), p0 = s/2, so index x grows toward the patient's right.
  Volume v = Store(kDims, RasAffine(kDims, kSpacing), MarkerOnly);
  v.has_orientation = false;
  v.orientation_source = volume::OrientationSource::kNone;
  v.spacing = kSpacing;
  const double anterior = BrightColumn(Image(v, Request("anterior")), 72, 72, 0.05f);
  EXPECT_LT(anterior, 0.4);
  EXPECT_GT(anterior, 0);
}

TEST(PatientSpace, ShearedAffineIsRefused) {
  Affine m = RasAffine(kDims, kSpacing);
  m[2] = 0.3;  // the third column leans along x: a gantry tilt
  Volume v = Store(kDims, RasAffine(kDims, kSpacing));
  try {
    volume::SetOrientation(v, m, volume::OrientationSource::kFlag);
    FAIL() << "a sheared affine was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("sheared"), std::string::npos) << e.what();
  }
}

TEST(PatientSpace, BackgroundTilesFollowTheObliqueBox) {
  const Affine ras = RasAffine(kDims, kSpacing);
  Affine oblique = ras;
  const double t = 35 * std::numbers::pi / 180;
  for (int c = 0; c < 4; ++c) {
    const double x = ras[c], y = ras[4 + c];
    oblique[c] = std::cos(t) * x - std::sin(t) * y;
    oblique[4 + c] = std::sin(t) * x + std::cos(t) * y;
  }
  const WorldFrame frame(kDims, oblique);
  for (const NamedView& view : NamedViews()) {
    CameraParams params;
    ApplyView(view.name, &params);
    params.zoom = 1.7;
    const Camera camera(params, frame, 96, 80);
    const auto tiles = SplitIntoTiles(96, 80, 8, 8);
    EXPECT_EQ(BackgroundTiles(camera, 0.4, tiles), BackgroundTilesPerPixel(camera, 0.4, tiles))
        << view.name;
  }
}

// ../shared/data, or ZC_SHARED_DATA_DIR from the environment (a checkout elsewhere).
std::string SharedData() {
  const char* env = std::getenv("ZC_SHARED_DATA_DIR");
  return env ? env : ZC_SHARED_DATA_DIR;
}

// The real DICOM series and a NIfTI written from it in RAS storage (voxels reordered, as
// dcm2niix writes them) render the same head for every view; mirrored left-right they do not.
TEST(PatientSpace, DicomAndNiftiOfTheSameHeadAgreeOnTheSides) {
  const std::string dir = SharedData() + "/dicom-mr-brain-pd";
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << dir << " is absent";
  const Volume dicom = volume::ReadVolume(dir);
  ASSERT_EQ(dicom.orientation_source, volume::OrientationSource::kDicom);
  const std::string letters = volume::OrientationLetters(dicom.orientation);
  // The storage whose index axes point R, A, S: axis c of the new grid is the DICOM axis whose
  // letter names that direction, reversed when it points the other way.
  std::array<int, 3> perm{};
  std::array<bool, 3> flip{};
  for (int c = 0; c < 3; ++c)
    for (int a = 0; a < 3; ++a) {
      const char l = letters[a];
      if ((c == 0 && (l == 'R' || l == 'L')) || (c == 1 && (l == 'A' || l == 'P')) ||
          (c == 2 && (l == 'S' || l == 'I'))) {
        perm[c] = a;
        flip[c] = l == 'L' || l == 'P' || l == 'I';
      }
    }
  auto reorder = [&](const std::array<bool, 3>& mirror) {
    const auto [n2, m2] = Restore(dicom.dims, dicom.orientation, perm, flip);
    Volume out = dicom;
    out.dims = n2;
    const auto* in = reinterpret_cast<const int16_t*>(dicom.data.data());
    auto* to = reinterpret_cast<int16_t*>(out.data.data());
    for (int64_t k = 0; k < n2[2]; ++k)
      for (int64_t j = 0; j < n2[1]; ++j)
        for (int64_t i = 0; i < n2[0]; ++i) {
          const int64_t q2[3] = {i, j, k};
          int64_t q[3];
          for (int c = 0; c < 3; ++c) {
            const int64_t x = mirror[c] ? n2[c] - 1 - q2[c] : q2[c];
            q[perm[c]] = flip[c] ? dicom.dims[perm[c]] - 1 - x : x;
          }
          to[out.Index(i, j, k)] = in[dicom.Index(q[0], q[1], q[2])];
        }
    volume::SetOrientation(out, m2, volume::OrientationSource::kSform);
    return out;
  };
  const std::string nii =
      (std::filesystem::temp_directory_path() / "zc_dicom_as_ras.nii.gz").string();
  volume::WriteVolume(reorder({false, false, false}), nii);
  const Volume as_nifti = volume::ReadVolume(nii);
  std::filesystem::remove(nii);
  EXPECT_EQ(volume::OrientationLetters(as_nifti.orientation), "RAS");
  const Volume mirrored = reorder({true, false, false});
  for (const char* view : {"anterior", "superior", "left"}) {
    SCOPED_TRACE(view);
    RenderRequest req = Request(view);
    req.tf = TransferFunction({{80, 1, 1, 1, 0}, {700, 1, 1, 1, 0.3}}, {});
    const auto want = Image(dicom, req);
    const double same = Psnr(want, Image(as_nifti, req));
    const double mirror = Psnr(want, Image(mirrored, req));
    std::printf("%s: DICOM vs NIfTI %.1f dB, vs the mirrored NIfTI %.1f dB\n", view, same, mirror);
    EXPECT_GE(same, 50.0);
    if (std::string(view) != "left") EXPECT_LT(mirror, same - 10.0);
  }
}

}  // namespace
}  // namespace zc::render
