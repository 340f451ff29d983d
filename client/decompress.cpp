#include <memory>

#include "client/commands.h"
#include "common/codec/decode.h"
#include "common/codec/zcv_file.h"
#include "common/util/check.h"
#include "common/util/strings.h"
#include "common/volume/io.h"

namespace zc::client {

void RegisterDecompress(CLI::App& app) {
  struct Args {
    std::string input, output;
    int threads = 0;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("decompress", "Decode a .zcv back to a volume file");
  cmd->add_option("FILE", args->input, ".zcv file")->required();
  cmd->add_option("-o,--output", args->output,
                  "output: .nii, .nii.gz, .nrrd or .raw (headerless little-endian, x fastest)")
      ->required();
  cmd->add_option("--threads", args->threads, "decoder threads (default: hardware threads)");
  cmd->callback([args] {
    const std::string out = ToLower(args->output);
    if (!(EndsWith(out, ".nii") || EndsWith(out, ".nii.gz") || EndsWith(out, ".nrrd") ||
          EndsWith(out, ".raw")))
      throw Error("--output '" + args->output + "': expected a .nii, .nii.gz, .nrrd or .raw file");
    const auto file = codec::ZcvFile::Open(args->input);
    const volume::Volume v = codec::DecodeToVolume(file->volume(), args->threads);
    volume::WriteVolume(v, args->output);
  });
}

}  // namespace zc::client
