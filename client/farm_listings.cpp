#include "client/farm_listings.h"

#include <ctime>

#include "common/util/human_units.h"
#include "common/util/strings.h"
#include "common/util/text_table.h"

namespace zc::client {
namespace {

using Json = nlohmann::json;

double Number(const Json& row, const char* key) {
  const auto it = row.find(key);
  return it != row.end() && it->is_number() ? it->get<double>() : 0.0;
}

std::string Text(const Json& row, const char* key) {
  const auto it = row.find(key);
  if (it == row.end() || it->is_null()) return "-";
  if (it->is_string()) return it->get<std::string>().empty() ? "-" : it->get<std::string>();
  return it->dump();
}

std::string Count(const Json& row, const char* key) {
  return row.contains(key) ? FormatNumber(Number(row, key), 12) : "-";
}

// The workers of a job: their names with the tiles each delivered, or how many there were.
std::string JobWorkers(const Json& job, bool with_tiles) {
  const auto it = job.find("workers");
  if (it == job.end() || !it->is_array() || it->empty()) return "-";
  if (!with_tiles && it->size() > 3) return std::to_string(it->size()) + " workers";
  std::string names;
  for (const auto& w : *it) {
    if (!names.empty()) names += with_tiles ? ", " : ",";
    names += Text(w, "name");
    if (with_tiles) names += " (" + Count(w, "tiles") + " tiles)";
  }
  return names;
}

// "ip:port" or "[v6]:port" without the port.
std::string HostOf(const std::string& address) {
  if (!address.empty() && address.front() == '[') {
    const size_t end = address.find(']');
    return end == std::string::npos ? address : address.substr(1, end - 1);
  }
  const size_t colon = address.find(':');
  if (colon != std::string::npos && address.find(':', colon + 1) == std::string::npos)
    return address.substr(0, colon);
  return address;
}

std::string Tiles(const Json& job) {
  return Count(job, "tiles_done") + "/" + Count(job, "tiles_total");
}

}  // namespace

std::string LocalTime(const Json& iso_time) {
  if (!iso_time.is_string()) return "-";
  const std::string s = iso_time.get<std::string>();
  std::tm utc{};
  if (!strptime(s.c_str(), "%Y-%m-%dT%H:%M:%S", &utc)) return s;
  const std::time_t t = timegm(&utc);
  std::tm local{};
  localtime_r(&t, &local);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%d %H:%M:%S", &local);
  return text;
}

std::string WorkersText(const Json& listing) {
  std::string out;
  if (const auto m = listing.find("master"); m != listing.end() && m->is_object()) {
    const int io = static_cast<int>(Number(*m, "io_threads"));
    out += "master: " + std::to_string(io) + " network thread" + (io == 1 ? "" : "s") + ", " +
           FormatSi(Number(*m, "messages_handled")) + " messages handled in " +
           FormatDuration(Number(*m, "serial_seconds")) + "\n";
  }
  const Json& workers = listing.at("workers");
  if (workers.empty()) return out + "no workers connected\n";
  // The cell servers' column only when a worker has one (redistribute farms); the address
  // without its port (the connection's, ephemeral).
  bool cells = false;
  for (const auto& w : workers) cells |= Text(w, "cell_server") != "-";
  using T = TextTable;
  std::vector<T::Column> columns = {{"NAME"},
                                    {"THR", T::kRight},
                                    {"SAMPLES/S", T::kRight},
                                    {"TILES", T::kRight},
                                    {"LATE", T::kRight},
                                    {"OUT", T::kRight},
                                    {"BUSY", T::kRight},
                                    {"IDLE", T::kRight},
                                    {"SENT", T::kRight},
                                    {"UP", T::kRight},
                                    {"ADDRESS"}};
  if (cells) columns.push_back({"CELLS"});
  T table(std::move(columns));
  for (const auto& w : workers) {
    std::vector<std::string> row = {Text(w, "name"),
                                    Count(w, "threads"),
                                    FormatSi(Number(w, "measured_samples_per_second")),
                                    Count(w, "tiles_done"),
                                    Count(w, "tiles_late"),
                                    Count(w, "tiles_in_flight"),
                                    FormatDuration(Number(w, "busy_seconds")),
                                    FormatDuration(Number(w, "idle_seconds")),
                                    FormatBytes(Number(w, "volume_bytes_sent")),
                                    FormatDuration(Number(w, "connected_seconds")),
                                    HostOf(Text(w, "address"))};
    if (cells) row.push_back(Text(w, "cell_server"));
    table.AddRow(std::move(row));
  }
  return out + table.Render();
}

std::string JobsText(const Json& listing, bool ended_shown) {
  const Json& jobs = listing.at("jobs");
  if (jobs.empty())
    return ended_shown ? "no jobs\n" : "no queued or running jobs (--all shows ended ones)\n";
  using T = TextTable;
  T table({{"ID", T::kRight},
           {"STATE"},
           {"CLIENT"},
           {"VOLUME"},
           {"SIZE", T::kRight},
           {"TILES", T::kRight},
           {"SUBMITTED"},
           {"TIME", T::kRight},
           {"WORKERS"}});
  for (const auto& j : jobs) {
    const std::string submitted = LocalTime(j.value("submitted_at", Json()));
    table.AddRow({Count(j, "id"), Text(j, "state"), Text(j, "client"), Text(j, "volume"),
                  j.contains("width") ? Count(j, "width") + "x" + Count(j, "height") : "-",
                  Tiles(j), submitted.size() > 5 ? submitted.substr(5) : submitted,
                  j.contains("seconds") ? FormatDuration(Number(j, "seconds")) : "-",
                  JobWorkers(j, false)});
  }
  return table.Render();
}

std::string JobText(const Json& j) {
  std::string out = "job " + Count(j, "id") + ": " + Text(j, "state") + "\n";
  const auto line = [&out](const char* label, const std::string& value) {
    out +=
        std::string("  ") + label + std::string(11 - std::string(label).size(), ' ') + value + "\n";
  };
  line("client", Text(j, "client"));
  line("volume", Text(j, "volume") + ", " + Count(j, "width") + "x" + Count(j, "height"));
  line("tiles", Count(j, "tiles_done") + " of " + Count(j, "tiles_total") + " done (" +
                    Count(j, "background_tiles") + " background, filled at submit)");
  line("submitted", LocalTime(j.value("submitted_at", Json())));
  line("started", LocalTime(j.value("started_at", Json())));
  line("ended", LocalTime(j.value("ended_at", Json())));
  line("time", FormatDuration(Number(j, "seconds")) + " since submit, " +
                   FormatDuration(Number(j, "frame_seconds")) + " rendering");
  line("workers", JobWorkers(j, true));
  if (Text(j, "message") != "-") line("message", Text(j, "message"));
  return out;
}

std::string VolumesText(const Json& listing) {
  const Json& volumes = listing.at("volumes");
  if (volumes.empty()) return "no volumes\n";
  TextTable table({{"NAME"}, {"SIZE", TextTable::kRight}, {"SHA-256"}});
  for (const auto& v : volumes)
    table.AddRow({Text(v, "name"), FormatBytes(Number(v, "bytes")), Text(v, "sha256")});
  return table.Render();
}

}  // namespace zc::client
