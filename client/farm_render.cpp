#include "client/farm_render.h"

#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>

#include "client/farm_connection.h"
#include "common/farm/job_spec.h"
#include "common/util/check.h"
#include "common/util/progress.h"
#include "common/util/strings.h"

namespace zc::client {
namespace {

// Receives the frame's bands (rows top to bottom, each band after the previous); returns the
// last band's summary (no pixels) and the frame's samples as floats.
proto::FrameResult ReceiveFrame(FarmConnection& connection, const proto::JobSubmit& job,
                                bool show_progress, FarmConnection::Deadline deadline,
                                double timeout_seconds, FloatBuffer& pixels) {
  std::unique_ptr<ProgressBar> bar;
  const size_t sample_bytes = farm::SampleBytes(job.pixel_format());
  uint32_t rows_received = 0;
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
    const auto& band = m.frame_result();
    if (band.width() != job.width() || band.height() != job.height() ||
        band.row0() != rows_received || band.row0() + band.rows() > band.height())
      throw Error("the master sent a frame band out of order or of the wrong size");
    const size_t row_samples = static_cast<size_t>(band.width()) * band.channels();
    if (band.pixels().size() != band.rows() * row_samples * sample_bytes)
      throw Error("the master sent a frame band of the wrong size");
    pixels.resize(static_cast<size_t>(band.height()) * row_samples);
    float* to = pixels.data() + band.row0() * row_samples;
    if (sample_bytes == 1) {  // b / 255 quantizes back to b when the image is written
      const auto* from = reinterpret_cast<const uint8_t*>(band.pixels().data());
      for (size_t i = 0; i < band.pixels().size(); ++i) to[i] = from[i] / 255.0f;
    } else {
      std::memcpy(to, band.pixels().data(), band.pixels().size());
    }
    rows_received += band.rows();
    if (rows_received == band.height()) {
      if (bar) bar->Finish();
      m.mutable_frame_result()->clear_pixels();  // keep the totals, not a second copy
      return std::move(*m.mutable_frame_result());
    }
  }
}

}  // namespace

Rendered RenderOnFarm(const proto::JobSubmit& job, const std::string& master,
                      const std::string& token_file, bool show_progress, double timeout_seconds) {
  FarmConnection connection(master, token_file);
  const auto start = std::chrono::steady_clock::now();
  const FarmConnection::Deadline deadline =
      timeout_seconds > 0 ? start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                        std::chrono::duration<double>(timeout_seconds))
                          : FarmConnection::Deadline::max();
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
  Rendered out;
  out.volume_sha256 = accepted.job_accepted().volume_sha256();
  if (accepted.job_accepted().index_to_world_size() == 12) {
    volume::Affine affine{};
    for (int i = 0; i < 12; ++i)
      affine[static_cast<size_t>(i)] = accepted.job_accepted().index_to_world(i);
    affine[15] = 1.0;
    out.affine = affine;
    out.orientation_source = accepted.job_accepted().orientation_source();
  }
  FloatBuffer pixels;
  const proto::FrameResult f =
      ReceiveFrame(connection, job, show_progress, deadline, timeout_seconds, pixels);
  out.frame.width = static_cast<int>(f.width());
  out.frame.height = static_cast<int>(f.height());
  out.frame.channels = static_cast<int>(f.channels());
  out.frame.pixels = std::move(pixels);
  out.frame.counters.samples = f.samples();
  out.frame.counters.samples_skipped = f.samples_skipped();
  out.frame.counters.cells_decoded = f.cells_decoded();
  out.frame.counters.cache_hits = f.cache_hits();
  out.frame.counters.rays_terminated = f.rays_terminated();
  out.frame.tiles = static_cast<int64_t>(render::SplitIntoTiles(static_cast<int>(job.width()),
                                                                static_cast<int>(job.height()),
                                                                static_cast<int>(job.tile_width()),
                                                                static_cast<int>(job.tile_height()))
                                             .size());
  out.workers.assign(f.workers().begin(), f.workers().end());
  out.master_seconds = f.seconds();
  out.background_tiles = f.background_tiles();
  out.totals = f;
  out.totals.clear_workers();
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace zc::client
