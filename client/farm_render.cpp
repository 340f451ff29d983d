#include "client/farm_render.h"

#include <chrono>
#include <cstdio>
#include <cstring>
#include <deque>
#include <map>
#include <memory>

#include "client/farm_connection.h"
#include "common/farm/job_spec.h"
#include "common/util/check.h"
#include "common/util/progress.h"
#include "common/util/strings.h"

namespace zc::client {
namespace {

using Clock = std::chrono::steady_clock;

FarmConnection::Deadline DeadlineAfter(Clock::time_point start, double timeout_seconds) {
  return timeout_seconds > 0 ? start + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(timeout_seconds))
                             : FarmConnection::Deadline::max();
}

// One frame put together from the master's bands (rows top to bottom, each band after the
// previous), as floats.
class FrameAssembly {
 public:
  explicit FrameAssembly(const proto::JobSubmit& job) : job_(job) {}
  // Adds `band`; true once the frame is complete. Throws zc::Error on a band out of order or
  // of the wrong size.
  bool Add(const proto::FrameResult& band) {
    const size_t sample_bytes = farm::SampleBytes(job_.pixel_format());
    if (band.width() != job_.width() || band.height() != job_.height() || band.row0() != rows_ ||
        band.row0() + band.rows() > band.height())
      throw Error("the master sent a frame band out of order or of the wrong size");
    const size_t row_samples = static_cast<size_t>(band.width()) * band.channels();
    if (band.pixels().size() != band.rows() * row_samples * sample_bytes)
      throw Error("the master sent a frame band of the wrong size");
    pixels_.resize(static_cast<size_t>(band.height()) * row_samples);
    float* to = pixels_.data() + band.row0() * row_samples;
    if (sample_bytes == 1) {  // b / 255 quantizes back to b when the image is written
      const auto* from = reinterpret_cast<const uint8_t*>(band.pixels().data());
      for (size_t i = 0; i < band.pixels().size(); ++i) to[i] = from[i] / 255.0f;
    } else {
      std::memcpy(to, band.pixels().data(), band.pixels().size());
    }
    rows_ += band.rows();
    return rows_ == band.height();
  }
  FloatBuffer& pixels() { return pixels_; }

 private:
  const proto::JobSubmit& job_;
  uint32_t rows_ = 0;
  FloatBuffer pixels_;
};

// What a finished farm job hands to the output stage: its frame, the master's totals (the last
// band's summary, without pixels) and the volume's identity from the master's acceptance.
Rendered FromFarm(const proto::JobSubmit& job, const proto::JobAccepted& accepted,
                  proto::FrameResult&& summary, FloatBuffer&& pixels) {
  Rendered out;
  out.volume_sha256 = accepted.volume_sha256();
  if (accepted.index_to_world_size() == 12) {
    volume::Affine affine{};
    for (int i = 0; i < 12; ++i) affine[static_cast<size_t>(i)] = accepted.index_to_world(i);
    affine[15] = 1.0;
    out.affine = affine;
    out.orientation_source = accepted.orientation_source();
  }
  summary.clear_pixels();
  out.frame.width = static_cast<int>(summary.width());
  out.frame.height = static_cast<int>(summary.height());
  out.frame.channels = static_cast<int>(summary.channels());
  out.frame.pixels = std::move(pixels);
  out.frame.counters.samples = summary.samples();
  out.frame.counters.samples_skipped = summary.samples_skipped();
  out.frame.counters.cells_decoded = summary.cells_decoded();
  out.frame.counters.cache_hits = summary.cache_hits();
  out.frame.counters.rays_terminated = summary.rays_terminated();
  out.frame.tiles = static_cast<int64_t>(render::SplitIntoTiles(static_cast<int>(job.width()),
                                                                static_cast<int>(job.height()),
                                                                static_cast<int>(job.tile_width()),
                                                                static_cast<int>(job.tile_height()))
                                             .size());
  out.workers.assign(summary.workers().begin(), summary.workers().end());
  out.master_seconds = summary.seconds();
  out.background_tiles = summary.background_tiles();
  out.totals = std::move(summary);
  out.totals.clear_workers();
  return out;
}

// Receives the frame's bands; returns the last band's summary and the frame's samples.
proto::FrameResult ReceiveFrame(FarmConnection& connection, const proto::JobSubmit& job,
                                bool show_progress, FarmConnection::Deadline deadline,
                                double timeout_seconds, FloatBuffer& pixels) {
  std::unique_ptr<ProgressBar> bar;
  FrameAssembly frame(job);
  proto::Progress last;
  bool said_waiting = false;
  while (true) {
    proto::Envelope m;
    try {
      m = connection.Receive(deadline);
    } catch (const FarmConnection::TimedOut&) {
      if (bar) bar->End("timed out");
      throw Error("--timeout: no frame after " + FormatNumber(timeout_seconds) + " s (" +
                  std::to_string(last.tiles_done()) + " of " + std::to_string(last.tiles_total()) +
                  " tiles done, " + std::to_string(last.workers()) + " workers connected)");
    } catch (const Error&) {
      if (bar) bar->End("failed");
      throw;
    }
    if (m.has_error()) {  // the line says how it ended, not a jump to 100%
      if (bar) bar->End(m.error().code() == proto::ERROR_CANCELLED ? "cancelled" : "failed");
      throw Error("the master says: " + m.error().message());
    }
    if (m.has_progress()) {
      last = m.progress();
      if (show_progress && m.progress().workers() == 0 && !said_waiting) {
        std::fprintf(stderr, "queued: waiting for workers (0 connected)\n");
        said_waiting = true;
      }
      if (!bar)
        bar =
            std::make_unique<ProgressBar>("farm render", m.progress().tiles_total(), show_progress);
      bar->Set(m.progress().tiles_done(), m.progress().eta_seconds());
      continue;
    }
    if (!m.has_frame_result()) continue;
    if (frame.Add(m.frame_result())) {
      if (bar) bar->Finish();
      pixels = std::move(frame.pixels());
      return std::move(*m.mutable_frame_result());
    }
  }
}

}  // namespace

Rendered RenderOnFarm(const proto::JobSubmit& job, const std::string& master,
                      const std::string& token_file, bool show_progress, double timeout_seconds) {
  FarmConnection connection(master, token_file);
  const auto start = Clock::now();
  const FarmConnection::Deadline deadline = DeadlineAfter(start, timeout_seconds);
  proto::Envelope submit;
  *submit.mutable_job_submit() = job;
  connection.Send(submit);
  proto::Envelope accepted;
  try {
    accepted = connection.ReceiveOrThrow(deadline);
  } catch (const FarmConnection::TimedOut&) {
    throw Error("--timeout: the master did not accept the job within " +
                FormatNumber(timeout_seconds) + " s");
  }
  if (!accepted.has_job_accepted()) throw Error("the master did not accept the job");
  FloatBuffer pixels;
  proto::FrameResult f =
      ReceiveFrame(connection, job, show_progress, deadline, timeout_seconds, pixels);
  Rendered out = FromFarm(job, accepted.job_accepted(), std::move(f), std::move(pixels));
  out.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return out;
}

void RenderSequenceOnFarm(const std::vector<proto::JobSubmit>& jobs, const std::string& master,
                          const std::string& token_file, bool show_progress, double timeout_seconds,
                          const std::function<void(size_t, Rendered&&)>& finished) {
  FarmConnection connection(master, token_file);
  const auto start = Clock::now();
  const FarmConnection::Deadline deadline = DeadlineAfter(start, timeout_seconds);
  ProgressBar bar("farm sequence", static_cast<int64_t>(jobs.size()), show_progress);
  struct InFlight {
    size_t index;
    proto::JobAccepted accepted;
    std::unique_ptr<FrameAssembly> frame;
  };
  std::map<uint64_t, InFlight> by_id;
  std::deque<size_t> awaiting_acceptance;  // submitted, in order
  size_t next = 0, done = 0;
  auto submit_next = [&] {
    proto::Envelope m;
    *m.mutable_job_submit() = jobs[next];
    connection.Send(m);
    awaiting_acceptance.push_back(next++);
  };
  // Frames stay queued at the master ahead of the workers, so that workers take the next
  // frame's tiles while the last tiles of the previous one finish.
  constexpr size_t kQueuedAhead = 3;
  bool said_waiting = false;
  while (done < jobs.size()) {
    while (next < jobs.size() && next - done < kQueuedAhead) submit_next();
    proto::Envelope m;
    try {
      m = connection.ReceiveOrThrow(deadline);
    } catch (const FarmConnection::TimedOut&) {
      throw Error("--timeout: " + std::to_string(done) + " of " + std::to_string(jobs.size()) +
                  " frames after " + FormatNumber(timeout_seconds) + " s");
    }
    if (m.has_job_accepted()) {
      if (awaiting_acceptance.empty()) throw Error("the master accepted a job it was not sent");
      const size_t index = awaiting_acceptance.front();
      awaiting_acceptance.pop_front();
      by_id[m.job_accepted().job_id()] =
          InFlight{index, m.job_accepted(), std::make_unique<FrameAssembly>(jobs[index])};
    } else if (m.has_progress()) {
      if (show_progress && m.progress().workers() == 0 && !said_waiting) {
        std::fprintf(stderr, "queued: waiting for workers (0 connected)\n");
        said_waiting = true;
      }
    } else if (m.has_frame_result()) {
      const auto it = by_id.find(m.frame_result().job_id());
      if (it == by_id.end()) throw Error("the master sent a frame of a job it was not sent");
      if (!it->second.frame->Add(m.frame_result())) continue;
      const size_t index = it->second.index;
      Rendered out =
          FromFarm(jobs[index], it->second.accepted, std::move(*m.mutable_frame_result()),
                   std::move(it->second.frame->pixels()));
      by_id.erase(it);
      out.seconds = std::chrono::duration<double>(Clock::now() - start).count();
      finished(index, std::move(out));
      ++done;
      bar.Advance();
    }
  }
  bar.Finish();
}

}  // namespace zc::client
