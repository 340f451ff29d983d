// zerocast workers|jobs|volumes|job|cancel --master [zc://]HOST[:PORT] [--token-file F] [--json]
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "client/commands.h"
#include "client/farm_connection.h"
#include "client/farm_listings.h"
#include "common/util/check.h"

namespace zc::client {
namespace {

struct Args {
  std::string master, token_file;
  bool json = false, all = false;
  uint64_t job = 0;
};

CLI::App* AddFarmCommand(CLI::App& app, const std::string& name, const std::string& help,
                         Args& args) {
  CLI::App* cmd = app.add_subcommand(name, help);
  cmd->add_option("--master", args.master, "[zc://]HOST[:PORT] of the master")
      ->envname("ZEROCAST_MASTER")
      ->required();
  cmd->add_option("--token-file", args.token_file, "shared secret")->envname("ZEROCAST_TOKEN_FILE");
  return cmd;
}

nlohmann::json Ask(const Args& args, const proto::ListRequest& request) {
  FarmConnection c(args.master, args.token_file);
  proto::Envelope req;
  *req.mutable_list_request() = request;
  c.Send(req);
  const proto::Envelope reply = c.ReceiveOrThrow();
  if (!reply.has_list_reply()) throw Error("unexpected reply from the master");
  return nlohmann::json::parse(reply.list_reply().json());
}

void Print(const nlohmann::json& j, bool json, const std::string& text) {
  std::fputs(json ? (j.dump(2) + "\n").c_str() : text.c_str(), stdout);
}

}  // namespace

void RegisterFarmCommands(CLI::App& app) {
  for (const char* what : {"workers", "jobs", "volumes"}) {
    auto args = std::make_shared<Args>();
    CLI::App* cmd = AddFarmCommand(app, what, std::string("List the master's ") + what, *args);
    cmd->add_flag("--json", args->json, "print one JSON object");
    const std::string name = what;
    if (name == "jobs")
      cmd->add_flag("--all", args->all,
                    "the ended jobs too (done, failed, cancelled; the master keeps the last "
                    "1000), newest first after the active ones");
    cmd->callback([args, name] {
      proto::ListRequest request;
      request.set_what(name == "workers" ? proto::LIST_WORKERS
                       : name == "jobs"  ? proto::LIST_JOBS
                                         : proto::LIST_VOLUMES);
      request.set_all(args->all);
      const nlohmann::json j = Ask(*args, request);
      Print(j, args->json,
            name == "workers" ? WorkersText(j)
            : name == "jobs"  ? JobsText(j, args->all)
                              : VolumesText(j));
    });
  }
  auto job_args = std::make_shared<Args>();
  CLI::App* job = AddFarmCommand(app, "job", "Show one job, active or ended", *job_args);
  job->add_option("JOB", job_args->job, "job id (see `zerocast jobs --all`)")->required();
  job->add_flag("--json", job_args->json, "print one JSON object");
  job_args->all = true;
  job->callback([job_args] {
    proto::ListRequest request;
    request.set_what(proto::LIST_JOBS);
    request.set_job_id(job_args->job);
    const nlohmann::json j = Ask(*job_args, request);
    if (!j.contains("job"))
      throw Error("the master at " + job_args->master +
                  " does not answer for one job (an older version): use `zerocast jobs`");
    Print(j, job_args->json, JobText(j.at("job")));
  });
  auto args = std::make_shared<Args>();
  CLI::App* cancel = AddFarmCommand(app, "cancel", "Cancel a job on the master", *args);
  cancel->add_option("JOB", args->job, "job id (see `zerocast jobs`)")->required();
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
