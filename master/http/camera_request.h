// A camera the web page sends (docs/live.md, "the viewer") as the farm job that renders it:
// the job `zerocast render VOLUME --azimuth A --elevation E --zoom Z --tf PRESET --size WxH
// [--shade] -o F.png` submits, so the frame equals that command's image byte for byte.
//
//   {"volume": "head", "azimuth": 30, "elevation": 10, "zoom": 1.2, "view": "", "tf": "auto",
//    "shade": false, "width": 512, "height": 512}
#pragma once

#include <nlohmann/json.hpp>

#include "proto/zerocast.pb.h"

namespace zc::master::http {

inline constexpr int kMaxViewerSide = 2048;

// Throws zc::Error naming the field: a missing volume, a value of the wrong type or out of
// range, a transfer function that is not a preset's name (the page never names files).
proto::JobSubmit JobFromCamera(const nlohmann::json& camera);

}  // namespace zc::master::http
