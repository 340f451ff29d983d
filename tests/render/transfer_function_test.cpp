#include "common/render/transfer_function.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "common/render/presets.h"
#include "common/util/check.h"

namespace zc::render {
namespace {

std::string ParseError(const std::string& text) {
  try {
    TransferFunction::FromJson(text, "my_tf.json");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

bool Contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

TEST(TransferFunction, ParsesPointsAndShading) {
  const auto tf = TransferFunction::FromJson(
      R"({"points": [[100, 1, 1, 1, 1], [0, 0, 0, 0, 0], [50, 0.5, 0.25, 0, 0.5]],
          "shade": true, "ambient": 0.1, "diffuse": 0.8, "specular": 0.4, "shininess": 50,
          "name": "test"})",
      "t.json");
  ASSERT_EQ(tf.points().size(), 3u);
  EXPECT_EQ(tf.points()[0].value, 0);
  EXPECT_EQ(tf.points()[1].value, 50);
  EXPECT_EQ(tf.points()[2].value, 100);
  EXPECT_TRUE(tf.shading().enabled);
  EXPECT_EQ(tf.shading().ambient, 0.1);
  EXPECT_EQ(tf.shading().diffuse, 0.8);
  EXPECT_EQ(tf.shading().specular, 0.4);
  EXPECT_EQ(tf.shading().shininess, 50);
  const auto defaults = TransferFunction::FromJson(R"({"points": [[0, 1, 1, 1, 1]]})", "t.json");
  EXPECT_FALSE(defaults.shading().enabled);
  EXPECT_EQ(defaults.shading().ambient, 0.3);
  EXPECT_EQ(defaults.shading().shininess, 20);
}

TEST(TransferFunction, ErrorsNameTheFileAndThePoint) {
  const std::string ok = "[0, 0, 0, 0, 0], [1, 1, 1, 1, 1], ";
  std::string e = ParseError(R"({"points": [)" + ok + "[2, 0.5, 0.5, 0.5, 1.5]]}");
  EXPECT_TRUE(Contains(e, "my_tf.json: points[2]: alpha 1.5 is outside [0, 1]")) << e;
  e = ParseError(R"({"points": [)" + ok + "[2, -0.1, 0.5, 0.5, 1]]}");
  EXPECT_TRUE(Contains(e, "my_tf.json: points[2]: r -0.1 is outside [0, 1]")) << e;
  e = ParseError(R"({"points": [)" + ok + "[2, 0.5, 0.5, 1]]}");
  EXPECT_TRUE(Contains(e, "my_tf.json: points[2]: expected [value, r, g, b, alpha]")) << e;
  EXPECT_TRUE(Contains(e, "4 elements")) << e;
  e = ParseError(R"({"points": [)" + ok + R"([2, 0.5, "x", 0.5, 1]]})");
  EXPECT_TRUE(Contains(e, "my_tf.json: points[2]: g must be a number, got a string")) << e;
  e = ParseError(R"({"points": [)" + ok + "[1e999, 0.5, 0.5, 0.5, 1]]}");
  // JSON has no infinities: an overflowing literal is refused by the parser, quoting it.
  EXPECT_TRUE(Contains(e, "my_tf.json: invalid JSON") && Contains(e, "1e999")) << e;
  e = ParseError(R"({"points": [)" + ok + "{\"v\": 1}]}");
  EXPECT_TRUE(Contains(e, "my_tf.json: points[2]: expected [value, r, g, b, alpha], got an object"))
      << e;
  e = ParseError(R"({"points": []})");
  EXPECT_TRUE(Contains(e, "my_tf.json") && Contains(e, "at least one point")) << e;
  e = ParseError(R"({"shade": true})");
  EXPECT_TRUE(Contains(e, "my_tf.json: missing \"points\"")) << e;
  e = ParseError(R"({"points": [[0, 0, 0, 0, 0]], "shading": true})");
  EXPECT_TRUE(Contains(e, "my_tf.json: unknown key \"shading\"")) << e;
  e = ParseError(R"({"points": [[0, 0, 0, 0, 0]], "shade": 1})");
  EXPECT_TRUE(Contains(e, "my_tf.json: \"shade\" must be true or false")) << e;
  e = ParseError(R"({"points": [[0, 0, 0, 0, 0]], "ambient": "high"})");
  EXPECT_TRUE(Contains(e, "my_tf.json: \"ambient\" must be a number")) << e;
  e = ParseError(R"({"points": [[0, 0, 0, 0, 0]], "shininess": -1})");
  EXPECT_TRUE(Contains(e, "my_tf.json: \"shininess\" -1")) << e;
  e = ParseError(R"({"points": [[0, 0, 0, 0, 0]],})");
  EXPECT_TRUE(Contains(e, "my_tf.json: invalid JSON")) << e;
  e = ParseError(R"([[0, 0, 0, 0, 0]])");
  EXPECT_TRUE(Contains(e, "my_tf.json: expected a JSON object")) << e;
  EXPECT_EQ(ParseError(R"({"points": [[0, 0, 0, 0, 0]], "comment": "fine"})"), "");
}

TEST(TransferFunction, ConstructorValidatesToo) {
  EXPECT_THROW(TransferFunction({}, {}, "x"), Error);
  EXPECT_THROW(TransferFunction({{0, 0, 0, 0, std::nan("")}}, {}, "x"), Error);
  EXPECT_THROW(TransferFunction({{INFINITY, 0, 0, 0, 0}}, {}, "x"), Error);
}

TEST(TransferFunction, LoadReadsAFileAndNamesMissingOnes) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("zc_tf_test_" + std::to_string(getpid()) + ".json"))
                               .string();
  {
    std::ofstream out(path);
    out << R"({"points": [[0, 0, 0, 0, 0], [1, 1, 1, 1, 2]]})";
  }
  try {
    TransferFunction::Load(path);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_TRUE(Contains(e.what(), path + ": points[1]: alpha 2")) << e.what();
  }
  {
    std::ofstream out(path);
    out << R"({"points": [[0, 0, 0, 0, 0], [1, 1, 1, 1, 1]]})";
  }
  EXPECT_EQ(TransferFunction::Load(path).points().size(), 2u);
  std::filesystem::remove(path);
  try {
    TransferFunction::Load(path);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_TRUE(Contains(e.what(), path)) << e.what();
  }
}

TEST(TransferFunction, LinearBetweenPointsAndClampedBeyondEnds) {
  const TransferFunction tf({{10, 0, 0, 0, 0}, {20, 1, 0.5, 0.25, 1}}, {});
  EXPECT_EQ(tf.Evaluate(-1e30), (std::array<double, 4>{0, 0, 0, 0}));
  EXPECT_EQ(tf.Evaluate(10), (std::array<double, 4>{0, 0, 0, 0}));
  EXPECT_EQ(tf.Evaluate(15), (std::array<double, 4>{0.5, 0.25, 0.125, 0.5}));
  EXPECT_EQ(tf.Evaluate(20), (std::array<double, 4>{1, 0.5, 0.25, 1}));
  EXPECT_EQ(tf.Evaluate(1e30), (std::array<double, 4>{1, 0.5, 0.25, 1}));
  EXPECT_EQ(tf.Evaluate(std::nan("")), (std::array<double, 4>{0, 0, 0, 0}));
  const TransferFunction single({{5, 0.2, 0.4, 0.6, 0.8}}, {});
  EXPECT_EQ(single.Evaluate(-3), (std::array<double, 4>{0.2, 0.4, 0.6, 0.8}));
  EXPECT_EQ(single.Evaluate(5), (std::array<double, 4>{0.2, 0.4, 0.6, 0.8}));
}

TEST(TransferFunction, EqualValuesMakeAStepTakingTheLaterPoint) {
  const auto tf = TransferFunction::FromJson(
      R"({"points": [[20, 1, 1, 1, 1], [10, 0, 0, 0, 0], [10, 1, 0, 0, 0.5], [0, 0, 0, 0, 0]]})",
      "step.json");
  EXPECT_EQ(tf.points()[1].a, 0);  // file order kept among equal values
  EXPECT_EQ(tf.points()[2].a, 0.5);
  EXPECT_EQ(tf.Evaluate(std::nextafter(10.0, 0.0))[3], 0);
  EXPECT_EQ(tf.Evaluate(10)[3], 0.5);
  EXPECT_EQ(tf.Evaluate(10)[0], 1);
  EXPECT_EQ(tf.Evaluate(15)[3], 0.75);
  // A step at the last point applies from its value on.
  const TransferFunction end({{0, 0, 0, 0, 0}, {1, 0, 0, 0, 0}, {1, 1, 1, 1, 1}}, {});
  EXPECT_EQ(end.Evaluate(std::nextafter(1.0, 0.0))[3], 0);
  EXPECT_EQ(end.Evaluate(1)[3], 1);
  EXPECT_EQ(end.Evaluate(2)[3], 1);
  // A step at the first point: below it, the first point.
  const TransferFunction begin({{0, 0, 0, 0, 0.25}, {0, 0, 0, 0, 1}, {1, 0, 0, 0, 1}}, {});
  EXPECT_EQ(begin.Evaluate(-1)[3], 0.25);
  EXPECT_EQ(begin.Evaluate(0)[3], 1);
}

TEST(TransferFunction, JsonRoundTrips) {
  ShadingParams shading;
  shading.enabled = true;
  shading.shininess = 7.25;
  const TransferFunction tf({{-1024.5, 0.1, 0.2, 0.3, 0}, {0.1, 1, 1, 1, 1.0 / 3}}, shading);
  const auto back = TransferFunction::FromJson(tf.ToJson(), "roundtrip");
  ASSERT_EQ(back.points().size(), 2u);
  EXPECT_EQ(back.points()[0].value, -1024.5);
  EXPECT_EQ(back.points()[1].value, 0.1);
  EXPECT_EQ(back.points()[1].a, 1.0 / 3);
  EXPECT_TRUE(back.shading().enabled);
  EXPECT_EQ(back.shading().shininess, 7.25);
}

double ExpectedCorrected(double alpha, double ratio) {
  return 1 - std::pow(1 - std::min(alpha, 1 - 1e-6), ratio);
}

TEST(BakedTransferFunction, OpacityCorrectionMatchesPowerLaw) {
  for (double ratio : {0.001, 0.25, 0.5, 1.0, 2.0, 64.0}) {
    for (double alpha : {0.0, 1e-9, 1e-4, 0.01, 0.3, 0.5, 0.9, 0.999999, 1.0}) {
      const TransferFunction tf({{0, 0.5, 0.5, 0.5, alpha}}, {});
      const BakedTransferFunction baked(tf, 0, 100, ratio, 64);
      const double expected = ExpectedCorrected(alpha, ratio);
      for (const Rgba& e : baked.table())
        EXPECT_NEAR(e.a, expected, 1e-6) << "alpha " << alpha << " ratio " << ratio;
      EXPECT_LE(baked.table()[0].a, 1.0f);
      if (alpha == 0) {
        EXPECT_EQ(baked.table()[0].a, 0.0f);
      }
    }
  }
  // α = 1 is clamped to 1 − 1e-6 first: at ratio 1 it stays below 1.
  const BakedTransferFunction one(TransferFunction({{0, 1, 1, 1, 1}}, {}), 0, 1, 1.0, 16);
  EXPECT_NEAR(one.table()[3].a, 1 - 1e-6, 1e-7);
}

TEST(BakedTransferFunction, TableSamplesAndLookupInterpolates) {
  const TransferFunction tf({{0, 0, 0, 0, 0}, {100, 1, 0.5, 0.25, 0.8}}, {});
  const BakedTransferFunction baked(tf, 0, 100, 1.0, 100);
  EXPECT_EQ(baked.entries(), 100);
  EXPECT_EQ(baked.vmin(), 0);
  EXPECT_EQ(baked.vmax(), 100);
  ASSERT_EQ(baked.table().size(), 101u);
  EXPECT_EQ(baked.table()[50].r, 0.5f);
  EXPECT_EQ(baked.table()[100].r, 1.0f);
  EXPECT_NEAR(baked.Lookup(50.5f).r, 0.505f, 1e-6);
  EXPECT_NEAR(baked.Lookup(50.5f).a, 0.5 * (baked.table()[50].a + baked.table()[51].a), 1e-6);
  EXPECT_EQ(baked.Lookup(-5.0f).r, 0.0f);
  EXPECT_EQ(baked.Lookup(100.0f).r, 1.0f);
  EXPECT_EQ(baked.Lookup(1e30f).r, 1.0f);
  EXPECT_EQ(baked.Lookup(std::nanf("")).r, 0.0f);
  // A constant range: every entry is Evaluate(vmin), whatever the value.
  const BakedTransferFunction constant(tf, 25, 25, 1.0, 8);
  for (const Rgba& e : constant.table()) EXPECT_EQ(e.r, 0.25f);
  EXPECT_EQ(constant.Lookup(1000.0f).r, 0.25f);
  EXPECT_EQ(constant.Lookup(-INFINITY).r, 0.25f);
}

// The packets interpolate from View::steps (entry and difference): Lookup's bits exactly.
TEST(BakedTransferFunction, StepRecordsGiveLookupsBits) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<ControlPoint> points;
  for (double v = -50; v <= 300; v += 350 * u(rng) * 0.05)
    points.push_back({v, u(rng), u(rng), u(rng), u(rng) < 0.3 ? 0.0 : u(rng)});
  const BakedTransferFunction baked(TransferFunction(std::move(points), {}), -3.5, 255, 0.5);
  const auto view = baked.view();
  ASSERT_NE(view.steps, nullptr);
  std::uniform_real_distribution<float> value(-10.0f, 270.0f);
  for (int n = 0; n < 20000; ++n) {
    const float v = n < 3 ? std::array{-3.5f, 255.0f, 1e30f}[n] : value(rng);
    float f;
    const Rgba* e = view.Entry(v, &f);
    const RgbaStep& s = view.steps[e - view.table];
    EXPECT_EQ(s.lo.a, e[0].a);
    const Rgba want = baked.Lookup(v);
    const float got[4] = {s.lo.r + s.d.r * f, s.lo.g + s.d.g * f, s.lo.b + s.d.b * f,
                          s.lo.a + s.d.a * f};
    ASSERT_EQ(got[0], want.r) << v;
    ASSERT_EQ(got[1], want.g) << v;
    ASSERT_EQ(got[2], want.b) << v;
    ASSERT_EQ(got[3], want.a) << v;
  }
}

// A transfer function full of transparent gaps and thin visible spikes and steps.
TransferFunction GappyTransferFunction(std::mt19937_64& rng, double vmin, double vmax) {
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<ControlPoint> points;
  double v = vmin - 0.1 * (vmax - vmin);
  while (v < vmax + 0.1 * (vmax - vmin)) {
    const double a = u(rng) < 0.6 ? 0.0 : u(rng);
    points.push_back({v, u(rng), u(rng), u(rng), a});
    if (u(rng) < 0.2) points.push_back({v, u(rng), u(rng), u(rng), 0.0});  // a step
    v += (vmax - vmin) * (u(rng) < 0.5 ? 1e-4 : 0.03) * u(rng);
  }
  return TransferFunction(std::move(points), {});
}

TEST(BakedTransferFunction, AnyVisibleIsConsistentWithLookup) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  struct Config {
    double vmin, vmax;
    int entries;
  };
  int false_ranges = 0, true_ranges = 0;
  for (const Config& config : {Config{-1000, 3000, 4096}, Config{100, 101, 16}, Config{0, 255, 256},
                               Config{-0.5, 0.25, 4096}}) {
    const double width = config.vmax - config.vmin;
    for (int trial = 0; trial < 3; ++trial) {
      const TransferFunction tf = GappyTransferFunction(rng, config.vmin, config.vmax);
      const BakedTransferFunction baked(tf, config.vmin, config.vmax, 0.5 + u(rng), config.entries);
      for (int r = 0; r < 300; ++r) {
        const double lo = config.vmin - 0.05 * width + 1.1 * width * u(rng);
        const double span = width / config.entries * (u(rng) < 0.3 ? 0.0 : 4 * u(rng) * u(rng));
        const double hi = lo + span;
        // The definition, by brute force over the entries Lookup can touch.
        bool expected = false;
        const float p_lo = baked.Position(static_cast<float>(lo));
        const float p_hi = baked.Position(static_cast<float>(hi));
        const int first = std::min(static_cast<int>(p_lo), config.entries - 1);
        const int last = std::min(static_cast<int>(p_hi) + 1, config.entries);
        for (int i = first; i <= last; ++i) expected |= baked.table()[i].a > 0;
        ASSERT_EQ(baked.AnyVisible(lo, hi), expected) << lo << " " << hi;
        if (expected) {
          ++true_ranges;
          continue;
        }
        ++false_ranges;
        // Every float in [lo, hi] and both float roundings of the bounds.
        float v = static_cast<float>(lo);
        if (static_cast<double>(v) < lo) v = std::nextafter(v, INFINITY);
        ASSERT_EQ(baked.Lookup(static_cast<float>(lo)).a, 0.0f);
        ASSERT_EQ(baked.Lookup(static_cast<float>(hi)).a, 0.0f);
        for (int64_t n = 0; static_cast<double>(v) <= hi; ++n, v = std::nextafter(v, INFINITY)) {
          ASSERT_LT(n, 10000000);
          ASSERT_EQ(baked.Lookup(v).a, 0.0f) << "v " << v << " in [" << lo << ", " << hi << "]";
        }
      }
    }
  }
  EXPECT_GT(false_ranges, 200);
  EXPECT_GT(true_ranges, 200);
}

TEST(BakedTransferFunction, AnyVisibleEdgeCases) {
  const TransferFunction tf({{0, 1, 1, 1, 0}, {50, 1, 1, 1, 0}, {50, 1, 1, 1, 1}}, {});
  const BakedTransferFunction baked(tf, 0, 100, 1.0, 100);
  EXPECT_FALSE(baked.AnyVisible(0, 48.5));
  EXPECT_TRUE(baked.AnyVisible(0, 49.5));  // reads entry 50 (interpolation neighbour)
  EXPECT_TRUE(baked.AnyVisible(60, 70));
  EXPECT_TRUE(baked.AnyVisible(-1e300, 1e300));
  EXPECT_FALSE(baked.AnyVisible(-1e300, -1));
  EXPECT_TRUE(baked.AnyVisible(101, 1e300));
  EXPECT_FALSE(baked.AnyVisible(60, 59));  // empty range
  EXPECT_TRUE(baked.AnyVisible(std::nan(""), 1));
  const BakedTransferFunction invisible(TransferFunction({{0, 1, 1, 1, 0}}, {}), 0, 10, 1, 64);
  EXPECT_FALSE(invisible.AnyVisible(-1e300, 1e300));
}

VolumeStats BimodalU8() {
  VolumeStats s{0, 255, std::vector<uint64_t>(256, 0)};
  for (int i = 0; i < 256; ++i) {
    const double bg = 1e6 * std::exp(-0.5 * std::pow((i - 5) / 3.0, 2));
    const double fg = 2e5 * std::exp(-0.5 * std::pow((i - 120) / 25.0, 2));
    s.histogram[i] = static_cast<uint64_t>(bg + fg);
  }
  return s;
}

void ExpectUsable(const TransferFunction& tf, const VolumeStats& s, const std::string& what) {
  ASSERT_FALSE(tf.points().empty()) << what;
  const BakedTransferFunction baked(tf, s.value_min, s.value_max, 0.5);
  EXPECT_TRUE(baked.AnyVisible(s.value_min, s.value_max)) << what;
  // Round-trips through its own file format (so it is valid).
  EXPECT_NO_THROW(TransferFunction::FromJson(tf.ToJson(), what)) << what;
}

TEST(Presets, NamesAndUnknownName) {
  EXPECT_EQ(PresetNames(), (std::vector<std::string>{"auto", "ct-bone", "ct-skin", "mri"}));
  try {
    Preset("bones", BimodalU8());
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_TRUE(Contains(e.what(), "'bones'")) << e.what();
    EXPECT_TRUE(Contains(e.what(), "auto, ct-bone, ct-skin, mri")) << e.what();
  }
  EXPECT_THROW(Preset("auto", VolumeStats{5, 1, {}}), Error);
  EXPECT_THROW(Preset("auto", VolumeStats{0, INFINITY, {}}), Error);
}

TEST(Presets, AutoSeparatesBackgroundFromForeground) {
  const VolumeStats s = BimodalU8();
  const TransferFunction tf = Preset("auto", s);
  ExpectUsable(tf, s, "auto");
  EXPECT_EQ(tf.Evaluate(5)[3], 0);    // background peak
  EXPECT_EQ(tf.Evaluate(20)[3], 0);   // its tail
  EXPECT_GT(tf.Evaluate(120)[3], 0);  // foreground peak
  EXPECT_LT(tf.Evaluate(120)[3], 0.1);
  EXPECT_GT(tf.Evaluate(255)[3], tf.Evaluate(120)[3]);
  EXPECT_GT(tf.points().front().value, 20);
  EXPECT_LT(tf.points().front().value, 90);
  const TransferFunction mri = Preset("mri", s);
  ExpectUsable(mri, s, "mri");
  EXPECT_EQ(mri.Evaluate(5)[3], 0);
  EXPECT_GT(mri.Evaluate(150)[3], 0);
}

TEST(Presets, AutoNeverFullyTransparent) {
  std::vector<VolumeStats> cases = {
      {0, 1, {}},                                // no histogram
      {0, 1, {100}},                             // one bin
      {-5, 5, std::vector<uint64_t>(64, 10)},    // uniform
      {0, 1000, {999999, 0, 0, 0, 0, 0, 0, 1}},  // a single bright voxel
      {0, 1000, {1, 0, 0, 0, 0, 0, 0, 999999}},  // a single dark voxel
      {0, 1000, {0, 0, 0, 0, 0, 0, 0, 0}},       // empty histogram counts
      {-1024, 3071, std::vector<uint64_t>(4096, 0)},
  };
  cases.back().histogram[24] = 5000000;    // air at −1000
  cases.back().histogram[1064] = 3000000;  // soft tissue at 40
  cases.back().histogram[2024] = 200000;   // bone at 1000
  for (size_t i = 0; i < cases.size(); ++i) {
    for (const char* name : {"auto", "mri"}) {
      const TransferFunction tf = Preset(name, cases[i]);
      ExpectUsable(tf, cases[i], std::string(name) + " case " + std::to_string(i));
      EXPECT_GT(tf.Evaluate(cases[i].value_max)[3], 0) << name << " case " << i;
    }
  }
  // The CT-like histogram: air transparent, tissue visible.
  const TransferFunction ct = Preset("auto", cases.back());
  EXPECT_EQ(ct.Evaluate(-1000)[3], 0);
  EXPECT_GT(ct.Evaluate(1000)[3], 0);
}

TEST(Presets, ConstantVolumeStillShowsSomething) {
  for (const char* name : {"auto", "mri"}) {
    const VolumeStats s{42, 42, {1000}};
    const TransferFunction tf = Preset(name, s);
    EXPECT_GT(tf.Evaluate(42)[3], 0) << name;
    EXPECT_LT(tf.Evaluate(42)[3], 0.1) << name;
    const BakedTransferFunction baked(tf, 42, 42, 0.5);
    EXPECT_TRUE(baked.AnyVisible(42, 42)) << name;
    EXPECT_GT(baked.Lookup(42.0f).a, 0) << name;
  }
}

TEST(Presets, CtPresetsFollowHounsfieldUnits) {
  const VolumeStats s{-1024, 3071, std::vector<uint64_t>(4096, 1)};
  const TransferFunction skin = Preset("ct-skin", s);
  ExpectUsable(skin, s, "ct-skin");
  EXPECT_EQ(skin.Evaluate(-1000)[3], 0);
  EXPECT_EQ(skin.Evaluate(-700)[3], 0);
  EXPECT_GT(skin.Evaluate(-300)[3], 0.1);
  EXPECT_GT(skin.Evaluate(40)[3], 0.3);
  EXPECT_GT(skin.Evaluate(40)[0], skin.Evaluate(40)[2]);  // warm flesh tone
  const TransferFunction bone = Preset("ct-bone", s);
  ExpectUsable(bone, s, "ct-bone");
  EXPECT_EQ(bone.Evaluate(-1000)[3], 0);
  EXPECT_EQ(bone.Evaluate(40)[3], 0);
  EXPECT_GT(bone.Evaluate(400)[3], 0.25);
  EXPECT_GT(bone.Evaluate(1500)[3], 0.8);
  EXPECT_EQ(bone.Evaluate(2000)[0], 1);
}

}  // namespace
}  // namespace zc::render
