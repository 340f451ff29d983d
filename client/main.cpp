// zerocast: the command-line client (docs/design.md §8). Exit status 0 success, 1 error, 2 bad
// usage.
#include <cstdio>
#include <exception>

#include "client/commands.h"
#include "common/util/check.h"

int main(int argc, char** argv) {
  CLI::App app{"ZeroCast: compressed-volume ray casting on ordinary machines"};
  app.require_subcommand(1);
  // A repeated flag takes its last value, as in most Unix tools.
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  app.set_version_flag("--version", std::string("zerocast ") + ZC_VERSION);
  zc::client::RegisterCompress(app);
  zc::client::RegisterInspect(app);
  zc::client::RegisterDecompress(app);
  zc::client::RegisterRender(app);
  zc::client::RegisterFarmCommands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  } catch (const zc::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "error: out of memory\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
