#include <cstdio>
#include <memory>

#include "client/commands.h"
#include "client/volume_flags.h"
#include "common/codec/encoder.h"
#include "common/codec/zcv_file.h"
#include "common/util/check.h"
#include "common/util/progress.h"
#include "common/util/strings.h"

namespace zc::client {

void RegisterCompress(CLI::App& app) {
  struct Args {
    std::string input, output, target = "7%";
    double psnr = 0, max_error = 0;
    int threads = 0;
    bool quiet = false;
    VolumeFlags flags;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd =
      app.add_subcommand("compress", "Encode a volume file as a .zcv (zero-bit encoding)");
  cmd->add_option("INPUT", args->input,
                  "volume: .nii[.gz], .hdr/.img, .nrrd/.nhdr, .mha/.mhd, .raw (+ flags or .json "
                  "sidecar), a directory of TIFF/PNG slices or a DICOM series directory")
      ->required();
  cmd->add_option("-o,--output", args->output, "output .zcv file")->required();
  CLI::Option* target = cmd->add_option("--target", args->target,
                                        "share of wavelet detail coefficients kept: a percentage "
                                        "(7%, 100% = lossless) or a fraction with a decimal point "
                                        "(0.07)")
                            ->capture_default_str();
  CLI::Option* psnr =
      cmd->add_option("--psnr", args->psnr,
                      "choose the smallest target whose PSNR (dB, over the data range) is at "
                      "least this")
          ->excludes(target);
  cmd->add_option("--max-error", args->max_error,
                  "choose the smallest target whose largest error (data units) is at most this")
      ->excludes(target);
  (void)psnr;
  cmd->add_option("--threads", args->threads, "encoder threads (default: hardware threads)");
  cmd->add_flag("--quiet", args->quiet, "print nothing on success");
  args->flags.Add(cmd);
  cmd->callback([args] {
    codec::EncodeOptions options;
    const codec::QualityRequest quality{args->psnr, args->max_error};
    if (args->psnr < 0 || args->max_error < 0)
      throw Error("--psnr and --max-error must be positive");
    options.target = quality.asked() ? 0.07 : ParseTarget(args->target);
    options.threads = args->threads;
    args->flags.ToRawOptions();  // flag errors before the (possibly long) read
    const volume::Volume vol = args->flags.Read(args->input);
    codec::EncodedVolume encoded;
    std::vector<double> tried;
    if (quality.asked()) {
      // Several encodes: a bar per attempt would mislead; the attempts are listed after.
      encoded = codec::EncodeForQuality(vol, quality, options, &tried);
    } else {
      ProgressBar bar("compress", 1000, !args->quiet);
      options.progress = [&bar](double f) { bar.Set(static_cast<int64_t>(f * 1000)); };
      encoded = codec::Encode(vol, options);
      bar.Finish();
    }
    codec::WriteZcv(encoded, args->output);
    if (!args->quiet && quality.asked()) {
      std::string list;
      for (double t : tried) list += (list.empty() ? "" : ", ") + FormatPercent(t);
      std::printf(
          "chose target %s: the smallest that meets %s%s%s (encodes tried: %s)\n",
          FormatPercent(encoded.info.target).c_str(),
          args->psnr > 0 ? ("--psnr " + FormatNumber(args->psnr)).c_str() : "",
          args->psnr > 0 && args->max_error > 0 ? " and " : "",
          args->max_error > 0 ? ("--max-error " + FormatNumber(args->max_error)).c_str() : "",
          list.c_str());
    }
    if (!args->quiet) {
      const auto file = codec::ZcvFile::Open(args->output);
      const auto& info = file->info();
      const double ratio =
          static_cast<double>(info.UncompressedBytes()) / static_cast<double>(file->file_size());
      std::printf(
          "%s: %lldx%lldx%lld %s -> %s, %llu bytes, ratio %.2f:1, %.3f bits/voxel, "
          "PSNR %.2f dB, max error %g\n",
          args->input.c_str(), static_cast<long long>(info.dims[0]),
          static_cast<long long>(info.dims[1]), static_cast<long long>(info.dims[2]),
          volume::VoxelTypeName(info.voxel_type), args->output.c_str(),
          static_cast<unsigned long long>(file->file_size()), ratio,
          8.0 * static_cast<double>(file->file_size()) /
              static_cast<double>(info.dims[0] * info.dims[1] * info.dims[2]),
          info.psnr_db, info.max_abs_error);
    }
  });
}

}  // namespace zc::client
