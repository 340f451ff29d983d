// EncodeForQuality (encoder.h): the search over targets for the smallest encoding that meets a
// requested PSNR or largest error. It drives the public Encode alone, so it lives apart from
// the encoder's phases.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "common/codec/encoder.h"
#include "common/util/check.h"

namespace zc::codec {
namespace {

using volume::Volume;

// How far an encoding is from meeting the request, in dB of PSNR or as the error's log: > 0 when
// it falls short, ≤ 0 when it meets it (the larger of the two when both are asked).
double Shortfall(const VolumeInfo& info, const QualityRequest& request) {
  double s = -std::numeric_limits<double>::infinity();
  if (request.min_psnr_db > 0)
    s = std::max(s, request.min_psnr_db - (std::isfinite(info.psnr_db) ? info.psnr_db : 1e9));
  if (request.max_error > 0) {
    const double e = std::max(info.max_abs_error, request.max_error * 1e-9);
    s = std::max(s, 20.0 * std::log10(e / request.max_error));
  }
  return s;
}

std::string DescribeRequest(const QualityRequest& request) {
  std::string out;
  if (request.min_psnr_db > 0) out += "--psnr " + std::to_string(request.min_psnr_db);
  if (request.max_error > 0)
    out += (out.empty() ? "" : " and ") + std::string("--max-error ") +
           std::to_string(request.max_error);
  return out;
}

}  // namespace

EncodedVolume EncodeForQuality(const Volume& vol, const QualityRequest& request,
                               const EncodeOptions& options, std::vector<double>* tried) {
  if (!request.asked()) throw Error("no quality asked for (--psnr or --max-error)");
  if (!(std::isfinite(request.min_psnr_db) && request.min_psnr_db >= 0 &&
        std::isfinite(request.max_error) && request.max_error >= 0))
    throw Error("--psnr and --max-error must be finite and positive");
  EncodeOptions o = options;
  auto encode = [&](double target) {
    o.target = target;
    if (tried) tried->push_back(target);
    return Encode(vol, o);
  };
  // Error shrinks as the target grows; in log(target) the PSNR is close to a straight line, so
  // a secant step on the measured shortfall gets near in a few encodes, then the bracket halves.
  constexpr double kMin = 1e-4, kTolerance = 1.02;
  double pass_t = 0, fail_t = 0, pass_s = 0, fail_s = 0;
  EncodedVolume best;
  double t =
      std::clamp(options.target > 0 && options.target < 1 ? options.target : 0.07, kMin, 1.0);
  for (int round = 0; round < 24; ++round) {
    EncodedVolume e = encode(t);
    const double s = Shortfall(e.info, request);
    if (s <= 0) {
      pass_t = t;
      pass_s = s;
      best = std::move(e);
    } else {
      if (t >= 1.0)
        throw Error(vol.source + ": " + DescribeRequest(request) +
                    " cannot be met: even lossless (--target 100%) reaches PSNR " +
                    (std::isfinite(e.info.psnr_db) ? std::to_string(e.info.psnr_db) : "inf") +
                    " dB, max error " + std::to_string(e.info.max_abs_error));
      fail_t = t;
      fail_s = s;
    }
    if (pass_t > 0 && fail_t > 0 && pass_t / fail_t <= kTolerance) break;
    if (pass_t > 0 && pass_t <= kMin) break;
    double next;
    if (pass_t > 0 && fail_t > 0) {
      // Secant in log(target) between the bracket's ends, kept inside it; halving where an end
      // is exact (its PSNR infinite: no line to follow).
      const double a = std::log(fail_t), b = std::log(pass_t);
      const double x = pass_s < -100 ? 0.5 * (a + b) : a + (b - a) * fail_s / (fail_s - pass_s);
      const double lo = a + 0.1 * (b - a), hi = b - 0.1 * (b - a);
      next = std::exp(std::clamp(x, lo, hi));
    } else if (pass_t > 0) {
      next = std::max(kMin, pass_t / (1.0 + std::min(1.0, std::max(0.15, -pass_s / 3.0))));
    } else {
      // Short by s dB: about 6 dB per doubling of the kept details at these targets.
      next = std::min(1.0, fail_t * std::pow(2.0, std::clamp(fail_s / 6.0, 0.25, 2.0)));
      if (fail_t >= 0.5) next = 1.0;
    }
    t = next;
  }
  if (pass_t == 0) throw Error(vol.source + ": no target met " + DescribeRequest(request));
  best.info.requested_psnr_db = request.min_psnr_db;
  best.info.requested_max_error = request.max_error;
  return best;
}

}  // namespace zc::codec
