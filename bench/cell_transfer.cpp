// zerocast-bench cells: reconstruction vs redistribution of the cells a worker needs (paper
// Fig. 3), over the redistribute mode's own cell servers and clients.
#include <unistd.h>
#include <csignal>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <thread>

#include "bench/bench_commands.h"
#include "bench/timing.h"
#include "common/codec/zcv_file.h"
#include "common/farm/job_spec.h"
#include "common/net/auth.h"
#include "common/redist/cell_peer.h"
#include "common/render/ray_caster.h"
#include "common/util/check.h"

namespace zc::bench {
namespace {

volatile std::sig_atomic_t g_stop = 0;

// Keys (block · 64 + cell) of the set, ascending.
std::vector<uint64_t> CellSet(const codec::CompressedVolume& volume, const CellsArgs& args) {
  const int64_t blocks = volume.block_count();
  std::vector<uint64_t> keys;
  if (args.set == "all") {
    keys.reserve(static_cast<size_t>(blocks) * 64);
    for (int64_t b = 0; b < blocks; ++b)
      for (int c = 0; c < 64; ++c) keys.push_back(static_cast<uint64_t>(b * 64 + c));
    return keys;
  }
  if (args.set != "visible") throw Error("--set must be all or visible, got '" + args.set + "'");
  // Cells whose range (rim included) the TF can make visible, plus the +x, +y, +z neighbours
  // a 5³ sample brick of such a cell reads: what the renderer would touch with this TF from
  // any viewpoint.
  const render::CompressedSource source(volume);
  render::RenderRequest req;
  req.width = req.height = 1;
  req.tf = farm::ResolveTransferFunction(farm::JobTransferFunction(args.tf), source,
                                         proto::SHADE_DEFAULT);
  const render::Scene scene(source, req);
  const auto bc = volume.block_counts();
  const std::array<int64_t, 3> grid{bc[0] * 4, bc[1] * 4, bc[2] * 4};
  std::vector<uint8_t> need(static_cast<size_t>(blocks) * 64, 0);
  for (int64_t b = 0; b < blocks; ++b) {
    if (!scene.BlockVisible(b)) continue;
    const int64_t bx = b % bc[0], by = (b / bc[0]) % bc[1], bz = b / (bc[0] * bc[1]);
    for (int c = 0; c < 64; ++c) {
      if (!scene.SupercellVisible(b, c >> 3) || !scene.CellVisible(b, c)) continue;
      const auto cc = codec::CellCoords(c);
      const int64_t g[3] = {bx * 4 + cc[0], by * 4 + cc[1], bz * 4 + cc[2]};
      for (int d = 0; d < 8; ++d) {
        const int64_t x = std::min(g[0] + (d & 1), grid[0] - 1),
                      y = std::min(g[1] + ((d >> 1) & 1), grid[1] - 1),
                      z = std::min(g[2] + ((d >> 2) & 1), grid[2] - 1);
        const int64_t nb = volume.BlockIndex(x / 4, y / 4, z / 4);
        need[static_cast<size_t>(nb * 64 + codec::CellIndex(static_cast<int>(x % 4),
                                                            static_cast<int>(y % 4),
                                                            static_cast<int>(z % 4)))] = 1;
      }
    }
  }
  for (size_t k = 0; k < need.size(); ++k)
    if (need[k]) keys.push_back(k);
  return keys;
}

int Serve(const codec::CompressedVolume& volume, const std::string& sha, const CellsArgs& a,
          const std::string& token) {
  std::shared_ptr<const redist::OwnedCells> cells;
  const double decode_s = Seconds([&] {
    cells = std::make_shared<redist::OwnedCells>(volume, redist::Part{a.part, a.parts}, 1);
  });
  redist::CellServer server(net::ParseHostPort(a.listen, "--listen"), token);
  server.Publish(sha, cells);
  std::signal(SIGTERM, [](int) { g_stop = 1; });
  std::signal(SIGINT, [](int) { g_stop = 1; });
  std::printf("%s\n", nlohmann::json{{"serving", server.address().ToString()},
                                     {"part", a.part},
                                     {"parts", a.parts},
                                     {"bytes_in_memory", cells->bytes()},
                                     {"decode_seconds", decode_s}}
                          .dump()
                          .c_str());
  std::fflush(stdout);
  while (!g_stop) ::usleep(50000);
  server.Stop();
  std::fprintf(stderr, "served %llu cells\n",
               static_cast<unsigned long long>(server.cells_served()));
  return 0;
}

}  // namespace

int RunCells(const CellsArgs& a) {
  if (a.parts == 0 || a.part >= a.parts) throw Error("--part must be I/N with 0 <= I < N");
  if (a.batch == 0) throw Error("--batch must be >= 1");
  const auto file = codec::ZcvFile::Open(a.volume);
  const codec::CompressedVolume& volume = file->volume();
  const std::string sha = file->Sha256();
  const std::string token = a.token_file.empty() ? "" : net::ReadTokenFile(a.token_file);
  if (a.mode == "serve") return Serve(volume, sha, a, token);
  const std::vector<uint64_t> keys = CellSet(volume, a);
  const int vpc = 64 * volume.ValuesPerVoxel();
  nlohmann::json out = {{"volume", a.volume}, {"set", a.set},     {"tf", a.tf},
                        {"part", a.part},     {"parts", a.parts}, {"set_cells", keys.size()}};
  if (a.mode == "decode") {
    // A compressed-mode worker reconstructs every cell of the set itself, on one thread.
    std::vector<float> values(static_cast<size_t>(vpc));
    double sum = 0;
    const double s = Seconds([&] {
      for (uint64_t k : keys) {
        volume.DecodeCellValues(static_cast<int64_t>(k / 64), static_cast<int>(k % 64),
                                values.data());
        sum += values[0];
      }
    });
    out["cells"] = keys.size();
    out["decode_seconds"] = s;
    out["ns_per_voxel"] = 1e9 * s / (static_cast<double>(keys.size()) * 64);
    out["checksum"] = sum;
    std::printf("%s\n", out.dump().c_str());
    return 0;
  }
  if (a.mode != "fetch") throw Error("mode must be serve, fetch or decode");
  if (a.peers.size() != a.parts) throw Error("--peers must list one HOST:PORT per part");
  // The cells other parts own, by owner; one connection (and thread) per owner, requests of
  // `batch` cells at a time.
  const int64_t blocks = volume.block_count();
  std::vector<std::vector<uint64_t>> by_owner(a.parts);
  for (uint64_t k : keys) {
    const uint32_t owner = redist::OwnerOf(static_cast<int64_t>(k / 64), blocks, a.parts);
    if (owner != a.part) by_owner[owner].push_back(k);
  }
  std::vector<uint64_t> bytes(a.parts, 0), mismatches(a.parts, 0), fetched(a.parts, 0);
  std::vector<std::string> errors(a.parts);
  // verify = false: the timed pass; verify = true: a second pass comparing every cell with a
  // local decode (not timed).
  const auto pass = [&](bool verify) {
    std::vector<std::thread> threads;
    for (uint32_t o = 0; o < a.parts; ++o) {
      if (by_owner[o].empty()) continue;
      threads.emplace_back([&, o, verify] {
        try {
          redist::CellClient client(net::ParseHostPort(a.peers[o], "--peers"), token,
                                    "cells-" + std::to_string(a.part));
          std::vector<float> values(static_cast<size_t>(vpc) * a.batch), check(vpc);
          const auto& mine = by_owner[o];
          for (size_t at = 0; at < mine.size(); at += a.batch) {
            const size_t n = std::min<size_t>(a.batch, mine.size() - at);
            const size_t got =
                client.Fetch(sha, {o, a.parts}, {mine.data() + at, n}, vpc, values.data());
            if (!verify) {
              bytes[o] += got;
              fetched[o] += n;
              continue;
            }
            for (size_t i = 0; i < n; ++i) {
              volume.DecodeCellValues(static_cast<int64_t>(mine[at + i] / 64),
                                      static_cast<int>(mine[at + i] % 64), check.data());
              if (!std::equal(check.begin(), check.end(), values.begin() + i * vpc))
                ++mismatches[o];
            }
          }
        } catch (const std::exception& e) {
          errors[o] = e.what();
        }
      });
    }
    for (auto& t : threads) t.join();
  };
  const double s = Seconds([&] { pass(false); });
  if (a.verify) pass(true);
  for (const auto& e : errors)
    if (!e.empty()) throw Error(e);
  uint64_t total_bytes = 0, total_cells = 0, total_bad = 0;
  for (uint32_t o = 0; o < a.parts; ++o) {
    total_bytes += bytes[o];
    total_cells += fetched[o];
    total_bad += mismatches[o];
  }
  out["cells"] = total_cells;
  out["bytes"] = total_bytes;
  out["fetch_seconds"] = s;
  out["mbit_per_s"] = s > 0 ? 8e-6 * static_cast<double>(total_bytes) / s : 0.0;
  out["batch"] = a.batch;
  if (a.verify) out["mismatched_cells"] = total_bad;
  std::printf("%s\n", out.dump().c_str());
  return a.verify && total_bad > 0 ? 1 : 0;
}

}  // namespace zc::bench
