#include "client/render_flags.h"

#include "client/sequence.h"

#include "common/farm/job_spec.h"
#include "common/image/image_io.h"
#include "common/render/camera.h"
#include "common/render/ray_caster.h"
#include "common/util/check.h"
#include "common/util/strings.h"

namespace zc::client {

void RenderFlags::Add(CLI::App* cmd) {
  cmd->add_option("VOLUME", volume,
                  ".zcv file, or any input `compress` reads (rendered uncompressed)")
      ->required();
  cmd->add_option("-o,--output", output, "image: .png, .exr, .tif")->required();
  cmd->add_option("--size", size, "WxH pixels")->capture_default_str();
  CLI::Option* azimuth_option =
      cmd->add_option("--azimuth", azimuth,
                      "degrees about the patient's superior axis; 0 is the anterior view, 90 the "
                      "patient's left side; A0:A1:STEP renders a sequence from A0 to A1")
          ->capture_default_str();
  cmd->add_option("--orbit", orbit,
                  "render a sequence of N frames turning 360/N degrees each from the given view "
                  "(-o frames/f_%04d.png or -o orbit.gif)");
  cmd->add_option("--fps", fps, "frames per second of an animated .gif")->capture_default_str();
  CLI::Option* elevation_option =
      cmd->add_option("--elevation", elevation, "degrees in [-90, 90]; positive looks down")
          ->capture_default_str();
  cmd->add_option("--view", view,
                  "a named view: anterior, posterior, left, right, superior, inferior (instead of "
                  "--azimuth/--elevation)")
      ->excludes(azimuth_option)
      ->excludes(elevation_option);
  cmd->add_option("--zoom", zoom, "magnification")->capture_default_str();
  cmd->add_option("--perspective", fov, "perspective camera with this field of view (degrees)");
  cmd->add_option("--tf", tf,
                  "transfer function: a preset (auto, ct-skin, ct-bone, mri) or a .json file")
      ->capture_default_str();
  cmd->add_option("--step", step, "sample spacing in units of the smallest voxel spacing")
      ->capture_default_str();
  cmd->add_option("--ert", ert, "early ray termination opacity (1 = never)")->capture_default_str();
  cmd->add_flag("--shade", shade, "Blinn-Phong shading");
  cmd->add_flag("--no-shade", no_shade, "no shading, even if the TF file asks for it");
  cmd->add_option("--background", background, "R,G,B in 0..1")->capture_default_str();
  cmd->add_flag("--alpha", alpha, "write RGBA with associated alpha, no background");
  cmd->add_option("--tile", tile, "tile size WxH")->capture_default_str();
  cmd->add_option("--threads", threads, "render threads (default: hardware threads)");
  cmd->add_option("--timeout", timeout,
                  "farm only: give up (exit 1) when no frame has come after this many seconds "
                  "(default: wait as long as it takes)");
  cmd->add_flag("--no-skip", no_skip, "disable empty-space skipping (same image, slower)");
  cmd->add_flag("--stats", stats, "print render counters to stderr");
  cmd->add_flag("--json", json, "print one JSON object on stdout");
  cmd->add_option("--master", master,
                  "render on a farm: [zc://]HOST[:PORT] of zerocast-master (VOLUME names a volume "
                  "it serves)")
      ->envname("ZEROCAST_MASTER");
  cmd->add_option("--token-file", token_file, "the farm's shared secret")
      ->envname("ZEROCAST_TOKEN_FILE");
  cmd->add_flag("--redistribute", redistribute,
                "farm only, the baseline the paper argues against: the volume's decoded cells "
                "are split over the workers started with --peers, which fetch the cells they "
                "lack from each other while rendering (same image)");
  raw.Add(cmd);
}

void RenderFlags::CheckCombination() const {
  if (shade && no_shade) throw Error("--shade and --no-shade contradict each other");
  // The image writer's own list of formats, checked before the (possibly long) render.
  try {
    (void)image::IsByteOutput(output);
  } catch (const Error& e) {
    throw Error(std::string("--output: ") + e.what());
  }
  if (!(timeout >= 0)) throw Error("--timeout must be a number of seconds ≥ 0");
  const std::vector<double> azimuths = SequenceAzimuths(azimuth, orbit);
  if (sequence()) {
    (void)SequenceOutputFor(output, static_cast<int>(azimuths.size()));
    if (EndsWith(ToLower(output), ".gif") && alpha)
      throw Error("--alpha: a .gif has no alpha channel (write f_%04d.png frames instead)");
  } else if (EndsWith(ToLower(output), ".gif")) {
    throw Error("-o '" + output +
                "': a .gif holds a frame sequence (--orbit N or --azimuth "
                "A0:A1:STEP); write one frame as .png");
  }
  if (fps < 1 || fps > 100) throw Error("--fps: 1 to 100 frames per second");
  if (timeout > 0 && !farm()) throw Error("--timeout applies to farm renders (--master)");
  if (redistribute && !farm())
    throw Error("--redistribute needs --master: it splits the volume over a farm's workers");
  if (!farm()) return;
  if (threads != 0)
    throw Error("--threads applies to local renders; farm workers use their own --threads");
  if (no_skip) throw Error("--no-skip applies to local renders only");
  if (!raw.dims.empty() || !raw.type.empty() || !raw.spacing.empty() || !raw.orientation.empty() ||
      raw.volume_index != 0)
    throw Error(
        "--dims/--type/--spacing/--orientation/--volume-index describe a local input file; "
        "with --master, VOLUME names a volume the master serves");
}

proto::JobSubmit RenderFlags::ToJob() const {
  proto::JobSubmit job;
  job.set_volume(volume);
  const auto frame = ParseSize(size, "--size");
  if (frame[0] > 65536 || frame[1] > 65536) throw Error("--size: at most 65536x65536");
  job.set_width(static_cast<uint32_t>(frame[0]));
  job.set_height(static_cast<uint32_t>(frame[1]));
  render::CameraParams camera{SequenceAzimuths(azimuth, orbit).front(), elevation, zoom, fov};
  if (!view.empty())
    render::ApplyView(view, &camera);  // a view is a pair of angles, here and on a farm
  job.set_azimuth(camera.azimuth_deg);
  job.set_elevation(camera.elevation_deg);
  job.set_zoom(zoom);
  job.set_perspective_fov(fov);
  job.set_step(step);
  job.set_ert(ert);
  const auto bg = ParseDouble3(background, "--background");
  job.set_background_r(static_cast<float>(bg[0]));
  job.set_background_g(static_cast<float>(bg[1]));
  job.set_background_b(static_cast<float>(bg[2]));
  job.set_alpha(alpha);
  job.set_shade(shade ? proto::SHADE_ON : (no_shade ? proto::SHADE_OFF : proto::SHADE_DEFAULT));
  const auto tiles = ParseSize(tile, "--tile");
  job.set_tile_width(static_cast<uint32_t>(tiles[0]));
  job.set_tile_height(static_cast<uint32_t>(tiles[1]));
  job.set_redistribute(redistribute);
  // An 8-bit file stores bytes: the workers quantize (the same function as the image
  // writer), and the frame crosses the network in a quarter of the bytes.
  job.set_pixel_format(image::IsByteOutput(output) ? proto::PIXEL_FORMAT_UINT8
                                                   : proto::PIXEL_FORMAT_FLOAT32);
  render::ValidateRequest(farm::UnresolvedRequest(job));  // before the (possibly long) load
  job.set_transfer_function_json(farm::JobTransferFunction(tf));
  if (farm()) farm::ValidateJob(job);
  return job;
}

std::vector<proto::JobSubmit> RenderFlags::ToJobs() const {
  const proto::JobSubmit first = ToJob();
  const std::vector<double> azimuths = SequenceAzimuths(azimuth, orbit);
  std::vector<proto::JobSubmit> jobs(azimuths.size(), first);
  // With --view the sequence turns from the view's azimuth; else each frame's is its own value.
  for (size_t i = 1; i < jobs.size(); ++i)
    jobs[i].set_azimuth(view.empty() ? azimuths[i] : first.azimuth() + (azimuths[i] - azimuths[0]));
  return jobs;
}

}  // namespace zc::client
