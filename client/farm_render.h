// A farm render from the client's side (docs/design.md §6): submit the job to the master, show its
// progress, and put the frame together from the bands of rows the master sends.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "client/rendered.h"
#include "proto/zerocast.pb.h"

namespace zc::client {

// Throws zc::Error with the master's words when it refuses or fails the job, and when no frame
// has come `timeout_seconds` after the submission (0: wait as long as it takes). With
// `show_progress`, a farm without workers is said on stderr, once.
Rendered RenderOnFarm(const proto::JobSubmit& job, const std::string& master,
                      const std::string& token_file, bool show_progress,
                      double timeout_seconds = 0);

// The jobs of a frame sequence on one connection, a few queued ahead at the master so the
// workers never wait between frames; `finished(index, frame)` is called as each frame completes
// (not necessarily in order). Errors and the timeout (for the whole sequence) as above.
void RenderSequenceOnFarm(const std::vector<proto::JobSubmit>& jobs, const std::string& master,
                          const std::string& token_file, bool show_progress, double timeout_seconds,
                          const std::function<void(size_t, Rendered&&)>& finished);

}  // namespace zc::client
