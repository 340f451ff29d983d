// The `zerocast` subcommands. Each Register* adds its subcommand to the app; the callback it
// installs throws zc::Error on failure (main turns that into "error: ..." and exit 1).
#pragma once

#include <CLI/CLI.hpp>

namespace zc::client {

void RegisterCompress(CLI::App& app);
void RegisterInspect(CLI::App& app);
void RegisterDecompress(CLI::App& app);
void RegisterRender(CLI::App& app);
void RegisterFarmCommands(CLI::App& app);

}  // namespace zc::client
