// zerocast workers|jobs|volumes|cancel --master [zc://]HOST[:PORT] [--token-file F] [--json]
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "client/commands.h"
#include "client/farm_connection.h"
#include "common/util/check.h"

namespace zc::client {
namespace {

void PrintList(const std::string& what, const nlohmann::json& j, bool json) {
  if (json) {
    std::printf("%s\n", j.dump(2).c_str());
    return;
  }
  const auto& rows = j.at(what);
  if (rows.empty()) std::printf("no %s\n", what.c_str());
  for (const auto& r : rows) {
    std::string line;
    for (auto it = r.begin(); it != r.end(); ++it)
      line += it.key() + "=" + (it->is_string() ? it->get<std::string>() : it->dump()) + "  ";
    std::printf("%s\n", line.c_str());
  }
}

}  // namespace

void RegisterFarmCommands(CLI::App& app) {
  struct Args {
    std::string master, token_file;
    bool json = false;
    uint64_t job = 0;
  };
  for (const char* what : {"workers", "jobs", "volumes"}) {
    auto args = std::make_shared<Args>();
    CLI::App* cmd = app.add_subcommand(what, std::string("List the master's ") + what);
    cmd->add_option("--master", args->master, "[zc://]HOST[:PORT] of the master")
        ->envname("ZEROCAST_MASTER")
        ->required();
    cmd->add_option("--token-file", args->token_file, "shared secret")
        ->envname("ZEROCAST_TOKEN_FILE");
    cmd->add_flag("--json", args->json, "print one JSON object");
    const std::string name = what;
    cmd->callback([args, name] {
      FarmConnection c(args->master, args->token_file);
      proto::Envelope req;
      req.mutable_list_request()->set_what(name == "workers" ? proto::LIST_WORKERS
                                           : name == "jobs"  ? proto::LIST_JOBS
                                                             : proto::LIST_VOLUMES);
      c.Send(req);
      const proto::Envelope reply = c.ReceiveOrThrow();
      if (!reply.has_list_reply()) throw Error("unexpected reply from the master");
      PrintList(name, nlohmann::json::parse(reply.list_reply().json()), args->json);
    });
  }
  auto args = std::make_shared<Args>();
  CLI::App* cancel = app.add_subcommand("cancel", "Cancel a job on the master");
  cancel->add_option("JOB", args->job, "job id (see `zerocast jobs`)")->required();
  cancel->add_option("--master", args->master, "[zc://]HOST[:PORT] of the master")
      ->envname("ZEROCAST_MASTER")
      ->required();
  cancel->add_option("--token-file", args->token_file, "shared secret")
      ->envname("ZEROCAST_TOKEN_FILE");
  cancel->callback([args] {
    FarmConnection c(args->master, args->token_file);
    proto::Envelope req;
    req.mutable_cancel()->set_job_id(args->job);
    c.Send(req);
    c.ReceiveOrThrow();
    std::printf("cancelled job %llu\n", static_cast<unsigned long long>(args->job));
  });
}

}  // namespace zc::client
