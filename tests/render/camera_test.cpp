#include "common/render/camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>

#include "common/util/check.h"

namespace zc::render {
namespace {

constexpr double kTol = 1e-12;

void ExpectNear(const Vec3d& a, const Vec3d& b, double tol = kTol) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}

Camera MakeCamera(double azimuth, double elevation, double zoom = 1, double fov = 0, int w = 64,
                  int h = 48) {
  CameraParams p;
  p.azimuth_deg = azimuth;
  p.elevation_deg = elevation;
  p.zoom = zoom;
  p.perspective_fov_deg = fov;
  return Camera(p, WorldFrame({100, 80, 60}, volume::IndexAffine({1.0, 1.5, 2.0})), w, h);
}

std::string ErrorMessage(const CameraParams& p) {
  try {
    ValidateCameraParams(p);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(CameraParams, RefusesOutOfRangeValues) {
  CameraParams p;
  p.elevation_deg = 90.5;
  EXPECT_NE(ErrorMessage(p).find("--elevation 90.5 must be within [-90, 90]"), std::string::npos);
  p.elevation_deg = -91;
  EXPECT_NE(ErrorMessage(p).find("--elevation"), std::string::npos);
  p.elevation_deg = std::nan("");
  EXPECT_NE(ErrorMessage(p).find("--elevation"), std::string::npos);
  p = {};
  p.zoom = 0;
  EXPECT_NE(ErrorMessage(p).find("--zoom 0"), std::string::npos);
  p.zoom = std::numeric_limits<double>::infinity();
  EXPECT_NE(ErrorMessage(p).find("--zoom"), std::string::npos);
  p = {};
  p.perspective_fov_deg = 180;
  EXPECT_NE(ErrorMessage(p).find("--perspective 180"), std::string::npos);
  p.perspective_fov_deg = -10;
  EXPECT_NE(ErrorMessage(p).find("--perspective"), std::string::npos);
  p = {};
  p.azimuth_deg = std::numeric_limits<double>::infinity();
  EXPECT_NE(ErrorMessage(p).find("--azimuth"), std::string::npos);
  p = {};
  p.elevation_deg = 90;
  p.azimuth_deg = -720;
  p.perspective_fov_deg = 179.9;
  EXPECT_EQ(ErrorMessage(p), "");
  EXPECT_THROW(Camera(CameraParams{}, WorldFrame({4, 4, 4}, volume::IndexAffine({1, 1, 1})), 0, 10),
               Error);
}

// Azimuth 0, elevation 0 is the anterior view: looking posterior (−y) at the face, the
// patient's right (+x) on the image's left.
TEST(Camera, DefaultIsTheAnteriorView) {
  const Camera cam = MakeCamera(0, 0);
  EXPECT_EQ(cam.view_dir(), (Vec3d{0, -1, -0.0}));
  EXPECT_EQ(cam.right(), (Vec3d{-1, 0, 0}));
  EXPECT_EQ(cam.up(), (Vec3d{0, 0, 1}));
  EXPECT_EQ(cam.frame().ToWorld(cam.frame().voxel_box_min()), (Vec3d{0, 0, 0}));
  EXPECT_EQ(cam.frame().ToWorld(cam.frame().voxel_box_max()), (Vec3d{100, 120, 120}));
  ExpectNear(cam.center(), {50, 60, 60});
  EXPECT_NEAR(cam.radius(), std::sqrt(100.0 * 100 + 120 * 120 + 120 * 120) / 2, kTol);
}

TEST(Camera, NamedViewsFollowSlicersButtons) {
  struct Want {
    const char* view;
    Vec3d dir, right, up;
  };
  const Want wants[] = {{"anterior", {0, -1, 0}, {-1, 0, 0}, {0, 0, 1}},
                        {"posterior", {0, 1, 0}, {1, 0, 0}, {0, 0, 1}},
                        {"left", {1, 0, 0}, {0, -1, 0}, {0, 0, 1}},
                        {"right", {-1, 0, 0}, {0, 1, 0}, {0, 0, 1}},
                        {"superior", {0, 0, -1}, {1, 0, 0}, {0, 1, 0}},
                        {"inferior", {0, 0, 1}, {-1, 0, 0}, {0, 1, 0}}};
  for (const Want& w : wants) {
    SCOPED_TRACE(w.view);
    CameraParams p;
    ApplyView(w.view, &p);
    EXPECT_EQ(ViewName(p), w.view);
    const Camera cam(p, WorldFrame({10, 10, 10}, volume::IndexAffine({1, 1, 1})), 8, 8);
    ExpectNear(cam.view_dir(), w.dir);
    ExpectNear(cam.right(), w.right);
    ExpectNear(cam.up(), w.up);
  }
  CameraParams p;
  try {
    ApplyView("front", &p);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--view 'front'"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("anterior"), std::string::npos);
  }
}

TEST(Camera, Azimuth90LooksAlongPlusX) {
  const Camera cam = MakeCamera(90, 0);
  ExpectNear(cam.view_dir(), {1, 0, 0});
  ExpectNear(cam.right(), {0, -1, 0});
  ExpectNear(cam.up(), {0, 0, 1});
}

TEST(Camera, Elevation90LooksDownWithExactRight) {
  for (double theta : {0.0, 30.0, 90.0, 200.0}) {
    const Camera cam = MakeCamera(theta, 90);
    const double t = theta * std::numbers::pi / 180;
    ExpectNear(cam.view_dir(), {0, 0, -1});
    EXPECT_EQ(cam.right(), (Vec3d{-std::cos(t), -std::sin(t), 0.0}));
    ExpectNear(cam.up(), {std::sin(t), -std::cos(t), 0});  // image up = the azimuth's forward
  }
}

TEST(Camera, ElevationMinus90LooksUp) {
  const Camera cam = MakeCamera(0, -90);
  ExpectNear(cam.view_dir(), {0, 0, 1});
  EXPECT_EQ(cam.right(), (Vec3d{-1, 0, 0}));
  ExpectNear(cam.up(), {0, 1, 0});
}

TEST(Camera, BasisIsOrthonormalNearThePoles) {
  for (double phi : {89.999999, -89.9999, 45.0, -10.0}) {
    const Camera cam = MakeCamera(33, phi);
    EXPECT_NEAR(Length(cam.view_dir()), 1, kTol);
    EXPECT_NEAR(Length(cam.right()), 1, kTol);
    EXPECT_NEAR(Length(cam.up()), 1, kTol);
    EXPECT_NEAR(Dot(cam.right(), cam.view_dir()), 0, kTol);
    EXPECT_NEAR(Dot(cam.up(), cam.view_dir()), 0, kTol);
    EXPECT_NEAR(cam.right().z, 0, kTol);
    EXPECT_GT(cam.up().z, 0);  // image up points to +z whenever it can
  }
}

TEST(Camera, TopLeftPixelHasLargestBAndSmallestA) {
  const Camera cam = MakeCamera(20, 10);
  const Vec3d c = cam.center();
  auto ab = [&](int x, int y) {
    const Vec3d o = cam.PixelRay(x, y).origin - c;
    return std::pair{Dot(o, cam.right()), Dot(o, cam.up())};
  };
  const auto [a00, b00] = ab(0, 0);
  for (int y = 0; y < cam.height(); y += 7) {
    for (int x = 0; x < cam.width(); x += 5) {
      const auto [a, b] = ab(x, y);
      EXPECT_LE(a00, a + kTol);
      EXPECT_GE(b00, b - kTol);
    }
  }
  // h = R spans the smaller dimension (48): pixel centers at ±(R − R/48) vertically.
  const double step = 2 * cam.radius() / 48;
  EXPECT_NEAR(b00, (24 - 0.5) * step, 1e-9);
  EXPECT_NEAR(a00, -(32 - 0.5) * step, 1e-9);
}

TEST(Camera, OrthographicRaysStartOnThePlaneBehindTheBox) {
  const Camera cam = MakeCamera(123, -37, 2.5);
  for (int y : {0, 13, 47}) {
    for (int x : {0, 31, 63}) {
      const Ray ray = cam.PixelRay(x, y);
      EXPECT_EQ(ray.dir, cam.view_dir());
      EXPECT_NEAR(Dot(ray.origin - cam.center(), cam.view_dir()), -2 * cam.radius(), 1e-9);
    }
  }
}

TEST(Camera, CenterPixelOfOddImagePassesThroughBoxCenter) {
  for (double fov : {0.0, 40.0}) {
    const Camera cam = MakeCamera(37, 21, 1.7, fov, 33, 65);
    const Ray ray = cam.PixelRay(16, 32);
    const Vec3d to_center = cam.center() - ray.origin;
    const Vec3d off_axis = to_center - ray.dir * Dot(to_center, ray.dir);
    EXPECT_NEAR(Length(off_axis), 0, 1e-9) << "fov " << fov;
    EXPECT_GT(Dot(to_center, ray.dir), 0);
  }
}

TEST(Camera, PerspectiveRaysStartAtTheEyeAndDivergeSymmetrically) {
  const Camera cam = MakeCamera(0, 0, 1, 60, 64, 64);
  const double dist = cam.radius() / std::sin(30 * std::numbers::pi / 180);
  ExpectNear(cam.eye(), cam.center() - cam.view_dir() * dist, 1e-9);
  const Ray tl = cam.PixelRay(0, 0), tr = cam.PixelRay(63, 0);
  const Ray bl = cam.PixelRay(0, 63), br = cam.PixelRay(63, 63);
  for (const Ray* r : {&tl, &tr, &bl, &br}) {
    EXPECT_EQ(r->origin, cam.eye());
    EXPECT_NEAR(Length(r->dir), 1, kTol);
  }
  // Mirror images across the view axis: x components flip, z components flip.
  EXPECT_NEAR(tl.dir.x, -tr.dir.x, kTol);
  EXPECT_NEAR(tl.dir.z, bl.dir.z * -1, kTol);
  EXPECT_NEAR(tl.dir.y, br.dir.y, kTol);
  EXPECT_GT(tl.dir.x, 0);  // the image's left is the patient's right (+x)
  EXPECT_GT(tl.dir.z, 0);
  // The edge pixel centers are just inside the half field of view (30°).
  const double half_angle = std::atan(std::tan(30 * std::numbers::pi / 180) * 63 / 64);
  EXPECT_NEAR(std::atan2(-tr.dir.x, -tr.dir.y), half_angle, 1e-12);
}

TEST(Camera, EyeInsideTheVolumeGivesFiniteRays) {
  const Camera cam = MakeCamera(10, 5, 50, 90);
  EXPECT_TRUE(InsideBox(cam.eye(), Vec3d{0, 0, 0}, Vec3d{100, 120, 120}));
  for (int y = 0; y < cam.height(); y += 3) {
    for (int x = 0; x < cam.width(); x += 3) {
      const Ray ray = cam.PixelRay(x, y);
      double t0 = 0, t1 = 0;
      ASSERT_TRUE(IntersectBox(ray, Vec3d{0, 0, 0}, Vec3d{100, 120, 120}, &t0, &t1));
      EXPECT_LT(t0, 0);
      EXPECT_GT(t1, 0);
      EXPECT_TRUE(std::isfinite(t1));
      const SampleRange range = SampleIndexRange(ray, Vec3d{0, 0, 0}, Vec3d{100, 120, 120}, 0.5);
      EXPECT_EQ(range.first, 0);
      EXPECT_GT(range.count(), 0);
    }
  }
}

TEST(IntersectBox, AxisParallelRays) {
  const Vec3d lo{0, 0, 0}, hi{10, 20, 30};
  double t0 = 0, t1 = 0;
  ASSERT_TRUE(IntersectBox({{5, -5, 15}, {0, 1, 0}}, lo, hi, &t0, &t1));
  EXPECT_EQ(t0, 5);
  EXPECT_EQ(t1, 25);
  ASSERT_TRUE(IntersectBox({{5, 25, 15}, {0, -1, 0}}, lo, hi, &t0, &t1));
  EXPECT_EQ(t0, 5);
  EXPECT_EQ(t1, 25);
  // Negative zero direction components behave like positive zeros.
  ASSERT_TRUE(IntersectBox({{5, -5, 15}, {-0.0, 1, -0.0}}, lo, hi, &t0, &t1));
  EXPECT_EQ(t0, 5);
  // Outside the slab of a zero component: a miss, however close.
  EXPECT_FALSE(IntersectBox({{10.000000001, -5, 15}, {0, 1, 0}}, lo, hi, &t0, &t1));
  EXPECT_FALSE(IntersectBox({{5, -5, -1e-300}, {0, 1, 0}}, lo, hi, &t0, &t1));
  // Missing along the direction of travel still intersects the line (t < 0).
  ASSERT_TRUE(IntersectBox({{5, 50, 15}, {0, 1, 0}}, lo, hi, &t0, &t1));
  EXPECT_EQ(t0, -50);
  EXPECT_EQ(t1, -30);
}

TEST(IntersectBox, RaysOnFacesEdgesAndCorners) {
  const Vec3d lo{0, 0, 0}, hi{10, 20, 30};
  double t0 = 0, t1 = 0;
  for (const Vec3d& o : {Vec3d{0, -5, 15}, Vec3d{10, -5, 15}, Vec3d{5, -5, 0}, Vec3d{5, -5, 30},
                         Vec3d{0, -5, 0}, Vec3d{10, -5, 30}}) {
    ASSERT_TRUE(IntersectBox({o, {0, 1, 0}}, lo, hi, &t0, &t1)) << o.x << "," << o.z;
    EXPECT_EQ(t0, 5);
    EXPECT_EQ(t1, 25);
    const SampleRange r = SampleIndexRange({o, {0, 1, 0}}, lo, hi, 0.5);
    EXPECT_EQ(r.first, 10);
    EXPECT_EQ(r.last, 50);  // both faces included
  }
  // A diagonal touching the box in the single corner point (0, 0, 30).
  ASSERT_TRUE(IntersectBox({{-1, -1, 29}, Normalize({1, 1, 1})}, lo, hi, &t0, &t1));
  EXPECT_EQ(t0, t1);
  // Origin exactly on the entry plane of a non-zero component.
  ASSERT_TRUE(IntersectBox({{5, 0, 15}, {0, 1, 0}}, lo, hi, &t0, &t1));
  EXPECT_EQ(t0, 0);
  EXPECT_EQ(t1, 20);
}

TEST(SampleIndex, EstimatesUseCeilAndFloor) {
  EXPECT_EQ(FirstSampleIndex(-3, 0.5), 0);
  EXPECT_EQ(FirstSampleIndex(0, 0.5), 0);
  EXPECT_EQ(FirstSampleIndex(1.0, 0.5), 2);
  EXPECT_EQ(FirstSampleIndex(1.01, 0.5), 3);
  EXPECT_EQ(LastSampleIndex(1.0, 0.5), 2);
  EXPECT_EQ(LastSampleIndex(0.99, 0.5), 1);
  EXPECT_EQ(LastSampleIndex(-0.1, 0.5), -1);
  EXPECT_EQ(LastSampleIndex(1e300, 0.5), int64_t{1} << 52);
}

TEST(SampleIndex, RangeBoundariesAreInclusive) {
  const Vec3d lo{0, 0, 0}, hi{10, 10, 10};
  // Samples at y = -2 + 0.5k: k = 4 is y = 0 exactly, k = 24 is y = 10 exactly.
  SampleRange r = SampleIndexRange({{5, -2, 5}, {0, 1, 0}}, lo, hi, 0.5);
  EXPECT_EQ(r.first, 4);
  EXPECT_EQ(r.last, 24);
  EXPECT_EQ(r.count(), 21);
  // Just beyond: y = -2.1 + 0.5k never lands on a face.
  r = SampleIndexRange({{5, -2.1, 5}, {0, 1, 0}}, lo, hi, 0.5);
  EXPECT_EQ(r.first, 5);
  EXPECT_EQ(r.last, 24);
  // Behind the origin, or missing: empty.
  EXPECT_TRUE(SampleIndexRange({{5, 11, 5}, {0, 1, 0}}, lo, hi, 0.5).empty());
  EXPECT_TRUE(SampleIndexRange({{11, -2, 5}, {0, 1, 0}}, lo, hi, 0.5).empty());
  // Origin inside: starts at 0.
  r = SampleIndexRange({{5, 5, 5}, {0, -1, 0}}, lo, hi, 0.5);
  EXPECT_EQ(r.first, 0);
  EXPECT_EQ(r.last, 10);
}

// The range is exactly the set of k whose computed sample point is inside, for random rays and
// boxes, including grazing ones; checked by brute force one step around each end.
TEST(SampleIndex, RangeMatchesComputedPointsForRandomRays) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-1, 1);
  int non_empty = 0;
  for (int iter = 0; iter < 20000; ++iter) {
    const Vec3d lo{u(rng) * 3, u(rng) * 3, u(rng) * 3};
    const Vec3d hi = lo + Vec3d{1 + u(rng), 1 + u(rng), 1 + u(rng)} * 4;
    Vec3d origin{u(rng) * 10, u(rng) * 10, u(rng) * 10};
    if (iter % 3 == 0) origin[iter % 3] = (iter % 2) ? lo[iter % 3] : hi[iter % 3];
    // Aimed at the box, slightly enlarged, so most rays hit and many graze.
    const Vec3d fraction{0.5 + 0.55 * u(rng), 0.5 + 0.55 * u(rng), 0.5 + 0.55 * u(rng)};
    const Vec3d target = lo + (hi - lo).Mul(fraction);
    Vec3d dir = Normalize(target - origin);
    if (iter % 4 == 0) {  // in an axis-parallel plane
      dir[iter / 4 % 3] = 0;
      dir = Normalize(dir);
    }
    const double delta = 0.01 + 0.5 * (1 + u(rng));
    const Ray ray{origin, dir};
    const SampleRange r = SampleIndexRange(ray, lo, hi, delta);
    auto inside = [&](int64_t k) { return InsideBox(SamplePoint(ray, k, delta), lo, hi); };
    if (r.empty()) {
      double t0 = 0, t1 = 0;
      if (IntersectBox(ray, lo, hi, &t0, &t1) && t1 >= 0) {
        for (int64_t k = std::max<int64_t>(0, FirstSampleIndex(t0, delta) - 2);
             k <= LastSampleIndex(t1, delta) + 2; ++k)
          ASSERT_FALSE(inside(k)) << iter;
      }
      continue;
    }
    ++non_empty;
    ASSERT_TRUE(inside(r.first)) << iter;
    ASSERT_TRUE(inside(r.last)) << iter;
    if (r.first > 0) {
      ASSERT_FALSE(inside(r.first - 1)) << iter;
    }
    ASSERT_FALSE(inside(r.last + 1)) << iter;
    for (int64_t k = r.first; k <= r.last; ++k) ASSERT_TRUE(inside(k)) << iter << " k " << k;
    double t0 = 0, t1 = 0;
    ASSERT_TRUE(IntersectBox(ray, lo, hi, &t0, &t1));
    EXPECT_LE(std::abs(r.first - FirstSampleIndex(t0, delta)), 1) << iter;
    EXPECT_LE(std::abs(r.last - LastSampleIndex(t1, delta)), 1) << iter;
  }
  EXPECT_GT(non_empty, 10000);
}

TEST(SampleIndex, NearlyParallelGrazingRay) {
  // Starts one ulp below the top face, drifting up by far less than an ulp per step.
  const Vec3d lo{0, 0, 0}, hi{100, 100, 100};
  const Ray ray{{50, -10, std::nextafter(100.0, 0.0)}, Normalize({0, 1, 1e-18})};
  const SampleRange r = SampleIndexRange(ray, lo, hi, 0.5);
  EXPECT_EQ(r.first, 20);
  EXPECT_EQ(r.last, 220);
  const SampleRange node = SampleIndexRange(ray, {0, 0, 50}, {100, 50, 100}, 0.5);
  EXPECT_EQ(node.first, 20);
  EXPECT_EQ(node.last, 120);
}

}  // namespace
}  // namespace zc::render
