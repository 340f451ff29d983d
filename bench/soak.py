#!/usr/bin/python3
"""A farm soak (issue 23): a master and workers on loopback run for a given time while workers
are killed (SIGKILL) and restarted at random, clients submit renders and cancel them, hostile
connections send junk or hang silent, and (with --corrupt-cache) one worker's cached volume is
overwritten once. Every frame that completes must equal the local render of its camera, every
failed render must say why, the master and the workers not killed by the soak must stay up,
and their RSS is sampled to a CSV (the curve the note reports).

  bench/soak.py BUILD VOLUME.zcv [--minutes 20] [--workers 3] [--size 128x96] [--seed 1]
                [--rss-csv FILE] [--corrupt-cache] [--json]

Exit status 1 when a frame was wrong, a render hung past its --timeout or failed without a
message, or a daemon died on its own.
"""
import argparse
import io
import json
import os
import random
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

from PIL import Image


def pixels(path):
    with Image.open(path) as im:
        return im.mode, im.size, im.tobytes()


def rss_kb(pid):
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return 0


class Soak:
    def __init__(self, a):
        self.a = a
        self.rng = random.Random(a.seed)
        self.work = tempfile.mkdtemp(prefix="zc_soak_")
        self.zc = os.path.join(a.build, "client", "zerocast")
        os.makedirs(f"{self.work}/vols")
        shutil.copy(a.volume, f"{self.work}/vols/vol.zcv")
        self.token = f"{self.work}/token"
        with open(self.token, "w") as f:
            f.write("soak-secret-%d\n" % a.seed)
        os.chmod(self.token, 0o600)
        self.workers = {}  # name -> Popen
        self.killed = 0
        self.stats = dict(frames_ok=0, frames_wrong=0, failures_reported=0, failures_silent=0,
                          hung=0, cancels=0, hostile=0, kills=0, corruptions=0, deaths=[])
        self.rss = []  # (seconds, master kB, total workers kB)

    def start_master(self):
        log = open(f"{self.work}/master.log", "w")
        self.master = subprocess.Popen(
            [os.path.join(self.a.build, "master", "zerocast-master"), "--listen", "127.0.0.1:0",
             "--volumes", f"{self.work}/vols", "--token-file", self.token],
            stdout=log, stderr=subprocess.STDOUT)
        for _ in range(200):
            m = re.search(r"Listening on zc://(\S+)", open(f"{self.work}/master.log").read())
            if m:
                self.address = m.group(1)
                return
            time.sleep(0.05)
        raise SystemExit("the master did not start:\n" + open(f"{self.work}/master.log").read())

    def start_worker(self, name):
        log = open(f"{self.work}/{name}.log", "a")
        self.workers[name] = subprocess.Popen(
            [os.path.join(self.a.build, "worker", "zerocast-worker"), "--master", self.address,
             "--token-file", self.token, "--cache", f"{self.work}/cache-{name}", "--threads", "1",
             "--name", name], stdout=log, stderr=subprocess.STDOUT)

    def farm(self, *args):
        return [self.zc, *args, "--master", self.address, "--token-file", self.token]

    def references(self):
        self.cameras = [(az, el) for az in range(0, 360, 45) for el in (-20, 25)]
        self.reference = {}
        for az, el in self.cameras:
            out = f"{self.work}/ref_{az}_{el}.png"
            subprocess.run([self.zc, "render", f"{self.work}/vols/vol.zcv", "-o", out, "--size",
                            self.a.size, "--azimuth", str(az), "--elevation", str(el), "--shade"],
                           check=True, capture_output=True)
            self.reference[(az, el)] = pixels(out)

    def submit(self, renders):
        az, el = self.rng.choice(self.cameras)
        out = f"{self.work}/farm_{len(renders)}_{az}_{el}.png"
        p = subprocess.Popen(self.farm("render", "vol", "-o", out, "--size", self.a.size,
                                       "--azimuth", str(az), "--elevation", str(el), "--shade",
                                       "--timeout", "120"),
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        renders.append(dict(p=p, out=out, camera=(az, el), start=time.time()))

    def check(self, r):
        p = r["p"]
        out, err = p.communicate()
        if p.returncode == 0:
            if not os.path.exists(r["out"]):
                self.stats["failures_silent"] += 1
            elif pixels(r["out"]) == self.reference[r["camera"]]:
                self.stats["frames_ok"] += 1
            else:
                self.stats["frames_wrong"] += 1
                print(f"WRONG frame {r['out']} (camera {r['camera']})", file=sys.stderr)
        elif "--timeout" in err:
            self.stats["hung"] += 1
            print(f"render hung: {err.strip()[-300:]}", file=sys.stderr)
        elif "error" in err:
            self.stats["failures_reported"] += 1
        else:
            self.stats["failures_silent"] += 1
            print(f"render failed without a message ({p.returncode}): {err!r}", file=sys.stderr)

    def cancel_one(self):
        r = subprocess.run(self.farm("jobs", "--json"), capture_output=True, text=True)
        if r.returncode != 0:
            return
        jobs = json.loads(r.stdout).get("jobs", [])
        if jobs:
            subprocess.run(self.farm("cancel", str(self.rng.choice(jobs)["id"])),
                           capture_output=True)
            self.stats["cancels"] += 1

    def hostile(self):
        host, port = self.address.rsplit(":", 1)
        try:
            s = socket.create_connection((host, int(port)), timeout=2)
            if self.rng.random() < 0.5:
                s.sendall(os.urandom(self.rng.randint(1, 4096)))
            else:
                s.sendall(b"\x00\x00\x00\x10" + os.urandom(3))  # a frame that never completes
                time.sleep(0.5)
            s.close()
            self.stats["hostile"] += 1
        except OSError:
            pass

    def kill_worker(self):
        name = self.rng.choice(sorted(self.workers))
        self.workers[name].send_signal(signal.SIGKILL)
        self.workers[name].wait()
        self.stats["kills"] += 1
        return name

    def corrupt_cache(self):
        for name in sorted(self.workers):
            for root, _, files in os.walk(f"{self.work}/cache-{name}"):
                for f in files:
                    if f.endswith(".zcv"):
                        path = os.path.join(root, f)
                        size = os.path.getsize(path)
                        with open(path, "r+b") as fh:
                            fh.seek(size // 3)
                            fh.write(os.urandom(min(400_000, size // 3)))
                        self.stats["corruptions"] += 1
                        print(f"corrupted {path}", file=sys.stderr)
                        return

    def run(self):
        self.start_master()
        for i in range(self.a.workers):
            self.start_worker(f"w{i}")
        self.references()
        renders, dead_until = [], {}
        start = time.time()
        end = start + 60 * self.a.minutes
        next_rss = start
        corrupt_at = start + 0.4 * (end - start) if self.a.corrupt_cache else None
        while time.time() < end:
            now = time.time()
            for r in [r for r in renders if r["p"].poll() is not None]:
                self.check(r)
                renders.remove(r)
            for name, when in list(dead_until.items()):
                if now >= when:
                    self.start_worker(name)
                    del dead_until[name]
            for name, p in self.workers.items():
                if name not in dead_until and p.poll() is not None:
                    self.stats["deaths"].append(f"{name} exit {p.returncode}")
                    dead_until[name] = now  # restart it, but it counts
            if self.master.poll() is not None:
                self.stats["deaths"].append(f"master exit {self.master.returncode}")
                break
            if corrupt_at and now >= corrupt_at:
                self.corrupt_cache()
                corrupt_at = None
            x = self.rng.random()
            if x < 0.35 and len(renders) < 6:
                self.submit(renders)
            elif x < 0.42:
                self.cancel_one()
            elif x < 0.50:
                self.hostile()
            elif x < 0.53 and len(dead_until) < self.a.workers - 1:
                dead_until[self.kill_worker()] = now + self.rng.uniform(1, 5)
            if now >= next_rss:
                alive = [p.pid for n, p in self.workers.items() if n not in dead_until]
                self.rss.append((round(now - start, 1), rss_kb(self.master.pid),
                                 sum(rss_kb(pid) for pid in alive)))
                next_rss = now + 10
            time.sleep(self.rng.uniform(0.05, 0.4))
        for name in list(dead_until):
            self.start_worker(name)
        deadline = time.time() + 150
        for r in renders:
            try:
                r["p"].wait(timeout=max(1, deadline - time.time()))
            except subprocess.TimeoutExpired:
                r["p"].kill()
            self.check(r)
        for name, p in self.workers.items():
            if p.poll() is not None and p.returncode != -signal.SIGKILL:
                self.stats["deaths"].append(f"{name} exit {p.returncode}")
        if self.master.poll() is not None:
            self.stats["deaths"].append(f"master exit {self.master.returncode}")

    def stop(self):
        for p in [self.master, *self.workers.values()]:
            if p.poll() is None:
                p.terminate()
        for p in [self.master, *self.workers.values()]:
            try:
                p.wait(timeout=5)
            except subprocess.TimeoutExpired:
                p.kill()
        if self.a.keep:
            print(f"kept {self.work}", file=sys.stderr)
        else:
            shutil.rmtree(self.work, ignore_errors=True)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("build")
    p.add_argument("volume")
    p.add_argument("--minutes", type=float, default=20)
    p.add_argument("--workers", type=int, default=3)
    p.add_argument("--size", default="128x96")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--rss-csv")
    p.add_argument("--corrupt-cache", action="store_true")
    p.add_argument("--keep", action="store_true", help="keep the scratch directory and logs")
    p.add_argument("--json", action="store_true")
    a = p.parse_args()
    soak = Soak(a)
    try:
        soak.run()
    finally:
        soak.stop()
    s = soak.stats
    if a.rss_csv:
        with open(a.rss_csv, "w") as f:
            f.write("seconds,master_rss_kb,workers_rss_kb\n")
            for row in soak.rss:
                f.write(",".join(map(str, row)) + "\n")
    rss = soak.rss
    s["rss_master_kb_first_last_max"] = [rss[0][1], rss[-1][1], max(r[1] for r in rss)] if rss else []
    s["rss_workers_kb_first_last_max"] = [rss[0][2], rss[-1][2], max(r[2] for r in rss)] if rss else []
    if a.json:
        print(json.dumps(s, indent=2))
    else:
        print(f"{a.minutes:g} min: {s['frames_ok']} frames equal to their local render, "
              f"{s['frames_wrong']} wrong; {s['failures_reported']} failures reported to their "
              f"client, {s['failures_silent']} silent, {s['hung']} hung; {s['cancels']} cancels, "
              f"{s['kills']} worker kills, {s['hostile']} hostile connections, "
              f"{s['corruptions']} cache corruptions; daemon deaths: {s['deaths'] or 'none'}; "
              f"RSS master first/last/max {s['rss_master_kb_first_last_max']} kB, workers "
              f"{s['rss_workers_kb_first_last_max']} kB")
    bad = s["frames_wrong"] or s["failures_silent"] or s["hung"] or s["deaths"]
    return 1 if bad else 0


sys.exit(main())
