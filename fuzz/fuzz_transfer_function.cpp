// Transfer-function JSON (common/render/transfer_function.h): parse; a function that parses
// must write JSON that parses back to the same points and shading, and must bake and evaluate
// over any finite range without a fault.
#include <cfloat>
#include <cmath>
#include <cstdlib>
#include <string>

#include "common/render/transfer_function.h"
#include "common/util/check.h"

namespace {

bool SamePoints(const zc::render::TransferFunction& a, const zc::render::TransferFunction& b) {
  if (a.points().size() != b.points().size()) return false;
  for (size_t i = 0; i < a.points().size(); ++i) {
    const auto &p = a.points()[i], &q = b.points()[i];
    if (p.value != q.value || p.r != q.r || p.g != q.g || p.b != q.b || p.a != q.a) return false;
  }
  const auto &s = a.shading(), &t = b.shading();
  return s.enabled == t.enabled && s.ambient == t.ambient && s.diffuse == t.diffuse &&
         s.specular == t.specular && s.shininess == t.shininess;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  zc::render::TransferFunction tf;
  try {
    tf = zc::render::TransferFunction::FromJson(text, "fuzz input");
  } catch (const zc::Error&) {
    return 0;
  }
  const auto again = zc::render::TransferFunction::FromJson(tf.ToJson(), "round trip");
  if (!SamePoints(tf, again)) std::abort();
  const double lo = tf.points().front().value, hi = tf.points().back().value;
  for (double v : {lo, hi, 0.5 * lo + 0.5 * hi, lo - 1, hi + 1, std::nan("")}) {
    for (double c : tf.Evaluate(v))
      if (!(c >= 0 && c <= 1)) std::abort();
  }
  // Tables are baked over a volume's data range, which the readers and the .zcv loader keep
  // within float's (|x| <= FLT_MAX): the same precondition here.
  if (std::fabs(lo) <= FLT_MAX && std::fabs(hi) <= FLT_MAX) {
    const zc::render::BakedTransferFunction baked(tf, lo, hi, 0.5, 64);
    for (float v : {float(lo), float(hi), 0.0f, NAN, INFINITY, -INFINITY}) {
      const zc::render::Rgba c = baked.Lookup(v);
      if (!std::isfinite(c.r + c.g + c.b + c.a)) std::abort();
    }
  }
  return 0;
}
