// A farm render from the client's side (docs/design.md §6): submit the job to the master, show its
// progress, and put the frame together from the bands of rows the master sends.
#pragma once

#include <string>

#include "client/rendered.h"
#include "proto/zerocast.pb.h"

namespace zc::client {

// Throws zc::Error with the master's words when it refuses or fails the job.
Rendered RenderOnFarm(const proto::JobSubmit& job, const std::string& master,
                      const std::string& token_file, bool show_progress);

}  // namespace zc::client
