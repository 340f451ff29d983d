#!/usr/bin/python3
"""The web interface's page in a real browser (docs/live.md): headless Chromium, driven over
the DevTools protocol with the standard library only, opens the login URL with a camera in the
fragment, waits for the refined frame and checks the canvas equals `zerocast render` of that
camera byte for byte; drags the view for 5 s at 30 mouse moves per second, checks coarse frames
were drawn and the final refined frame equals the local render of the final camera; a worker
leaves while the page is open and the next frame still renders. Keeps a screenshot.

  live_page_test.py BUILD_DIR ARTIFACT_DIR      (exit 77: skipped, saying why)
"""
import base64, json, os, shutil, signal, socket, struct, subprocess, sys, tempfile, time
import urllib.request, zlib

HEAD = "/usr/share/mricron/templates/ch2.nii.gz"
CHROMIUM = "/usr/bin/chromium"


def skip(why):
    print("SKIPPED: " + why)
    sys.exit(77)


class WebSocket:
    """A client WebSocket (RFC 6455) over a plain socket: enough for the DevTools protocol."""

    def __init__(self, url):
        hostport, path = url[len("ws://"):].split("/", 1)
        host, port = hostport.rsplit(":", 1)
        self.sock = socket.create_connection((host, int(port)), timeout=60)
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall((f"GET /{path} HTTP/1.1\r\nHost: {hostport}\r\nUpgrade: websocket\r\n"
                           f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
                           "Sec-WebSocket-Version: 13\r\n\r\n").encode())
        self.buf = b""
        while b"\r\n\r\n" not in self.buf:
            self.buf += self.sock.recv(65536)
        head, self.buf = self.buf.split(b"\r\n\r\n", 1)
        assert b" 101 " in head.split(b"\r\n")[0], head

    def send(self, text):
        data, mask = text.encode(), os.urandom(4)
        n = len(data)
        hdr = bytes([0x81]) + (bytes([0x80 | n]) if n < 126 else
                               bytes([0x80 | 126]) + struct.pack(">H", n) if n < 65536 else
                               bytes([0x80 | 127]) + struct.pack(">Q", n))
        self.sock.sendall(hdr + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(data)))

    def _need(self, n):
        while len(self.buf) < n:
            chunk = self.sock.recv(1 << 20)
            if not chunk:
                raise EOFError("DevTools socket closed")
            self.buf += chunk

    def recv(self):
        message = b""
        while True:
            self._need(2)
            fin, op, n, off = self.buf[0] & 0x80, self.buf[0] & 15, self.buf[1] & 127, 2
            if n == 126:
                self._need(4)
                n, off = struct.unpack(">H", self.buf[2:4])[0], 4
            elif n == 127:
                self._need(10)
                n, off = struct.unpack(">Q", self.buf[2:10])[0], 10
            self._need(off + n)
            message += self.buf[off:off + n]
            self.buf = self.buf[off + n:]
            if fin and op != 9:
                return message.decode()


class Page:
    def __init__(self, ws_url):
        self.ws, self.next_id = WebSocket(ws_url), 0

    def call(self, method, **params):
        self.next_id += 1
        self.ws.send(json.dumps({"id": self.next_id, "method": method, "params": params}))
        while True:
            m = json.loads(self.ws.recv())
            if m.get("id") == self.next_id:
                if "error" in m:
                    raise RuntimeError(f"{method}: {m['error']}")
                return m["result"]

    def fire(self, method, **params):
        """Sends without waiting for the answer (call() skips it later)."""
        self.next_id += 1
        self.ws.send(json.dumps({"id": self.next_id, "method": method, "params": params}))

    def eval(self, js):
        r = self.call("Runtime.evaluate", expression=js, returnByValue=True)
        if "exceptionDetails" in r:
            raise RuntimeError(f"{js}: {r['exceptionDetails']}")
        return r["result"].get("value")

    def eval_async(self, js):
        r = self.call("Runtime.evaluate", expression=js, returnByValue=True, awaitPromise=True)
        if "exceptionDetails" in r:
            raise RuntimeError(f"{js}: {r['exceptionDetails']}")
        return r["result"].get("value")

    def wait(self, js, seconds=90):
        end = time.time() + seconds
        while time.time() < end:
            v = self.eval(js)
            if v:
                return v
            time.sleep(0.05)
        raise TimeoutError(js)


def png_rgb(path):
    """The RGB bytes of an 8-bit RGB PNG (what `zerocast render -o F.png` writes)."""
    data = open(path, "rb").read()
    pos, idat, width = 8, b"", 0
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            width, height, depth, colour = struct.unpack(">IIBB", body[:10])
            assert depth == 8 and colour == 2, (depth, colour)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    raw, stride, out, prev = zlib.decompress(idat), width * 3, bytearray(), bytearray(width * 3)
    for y in range(height):
        f, row = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = row[i - 3] if i >= 3 else 0
            b, c = prev[i], prev[i - 3] if i >= 3 else 0
            if f == 1: row[i] = (row[i] + a) & 255
            elif f == 2: row[i] = (row[i] + b) & 255
            elif f == 3: row[i] = (row[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                row[i] = (row[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        out += row
        prev = row
    return width, height, bytes(out)


CANVAS_RGB = """(() => { const c = document.getElementById('view');
  const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
  let s = ''; for (let i = 0; i < d.length; i += 4) s += String.fromCharCode(d[i], d[i+1], d[i+2]);
  return [c.width, c.height, btoa(s)]; })()"""


def main():
    build, artifacts = sys.argv[1], sys.argv[2]
    if not os.path.exists(CHROMIUM):
        skip("no /usr/bin/chromium (Debian package chromium, deploy/setup.sh)")
    if not os.path.exists(HEAD):
        skip("no " + HEAD + " (Debian package mricron-data)")
    work = tempfile.mkdtemp(prefix="zc_live_page_")
    procs = []

    def spawn(args, log):
        procs.append(subprocess.Popen(args, stdout=open(os.path.join(work, log), "w"),
                                      stderr=subprocess.STDOUT))
        return procs[-1]

    def read(log):
        return open(os.path.join(work, log)).read()

    def until(what, f, seconds=30):
        end = time.time() + seconds
        while time.time() < end:
            v = f()
            if v:
                return v
            time.sleep(0.05)
        raise TimeoutError(what)

    try:
        zerocast = os.path.join(build, "client/zerocast")
        os.makedirs(os.path.join(work, "vols"))
        vol = os.path.join(work, "vols/head.zcv")
        subprocess.run([zerocast, "compress", HEAD, "-o", vol], check=True, capture_output=True)
        spawn([os.path.join(build, "master/zerocast-master"), "--listen", "127.0.0.1:0",
               "--volumes", os.path.join(work, "vols"), "--http", "127.0.0.1:0"], "master.log")
        farm = until("master", lambda: [l.split("zc://")[1] for l in read("master.log").splitlines()
                                         if l.startswith("Listening on zc://")])[0]
        login = until("web", lambda: [l.split(": ", 1)[1] for l in read("master.log").splitlines()
                                      if l.startswith("Web interface: ")])[0]
        workers = [spawn([os.path.join(build, "worker/zerocast-worker"), "--master", farm,
                          "--cache", os.path.join(work, f"cache{i}"), "--threads", "1",
                          "--name", f"w{i}"], f"worker{i}.log") for i in (1, 2)]
        until("workers", lambda: read("master.log").count("joined") == 2)

        profile = os.path.join(work, "chromium")
        spawn([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
               "--remote-debugging-port=0", "--user-data-dir=" + profile,
               "--window-size=1100,900", "about:blank"], "chromium.log")
        port = until("DevTools", lambda: os.path.exists(os.path.join(profile, "DevToolsActivePort"))
                     and open(os.path.join(profile, "DevToolsActivePort")).read().split("\n")[0])
        targets = json.load(urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list"))
        page = Page([t for t in targets if t["type"] == "page"][0]["webSocketDebuggerUrl"])
        page.call("Page.enable")

        def local_render(camera, out):
            subprocess.run([zerocast, "render", vol, "-o", out, "--size",
                            f"{camera['width']}x{camera['height']}", "--azimuth",
                            repr(camera["azimuth"]), "--elevation", repr(camera["elevation"]),
                            "--zoom", repr(camera["zoom"]), "--tf", camera["tf"]]
                           + (["--shade"] if camera["shade"] else []),
                           check=True, capture_output=True)
            return png_rgb(out)

        def tiles_after_job_end():
            text = page.eval_async("fetch('/metrics').then(r => r.text())")
            return sum(float(l.rsplit(" ", 1)[1]) for l in text.splitlines()
                       if l.startswith("zerocast_worker_tiles_after_job_end_total{"))

        def check_latest_frame(name):
            seq = page.eval("zerocast.lastSeq")
            camera = page.eval(f"zerocast.sent[{seq}]")
            w, h, canvas = page.eval(CANVAS_RGB)
            lw, lh, local = local_render(camera, os.path.join(work, name + ".png"))
            assert (w, h) == (lw, lh), ((w, h), (lw, lh))
            differing = sum(a != b for a, b in zip(base64.b64decode(canvas), local))
            print(f"{name}: camera {camera}: {differing} of {w * h * 3} bytes differ from "
                  "`zerocast render`")
            assert differing == 0, name

        def drag(divisor):
            box = page.eval("(() => { const r = document.getElementById('view')"
                            ".getBoundingClientRect(); return [r.x + r.width / 2, r.y + r.height / 2]; })()")
            coarse_before = page.eval("zerocast.coarseFrames")
            refined_before = page.eval("zerocast.refinedFrames")
            sent_before = page.eval("Object.keys(zerocast.sent).length")
            x, y = box
            page.call("Input.dispatchMouseEvent", type="mousePressed", x=x, y=y, button="left",
                      clickCount=1)
            start = time.time()
            for i in range(150):
                x += 2
                y += 0.5 if i < 75 else -0.5
                page.fire("Input.dispatchMouseEvent", type="mouseMoved", x=x, y=y, button="left",
                          buttons=1)
                time.sleep(max(0, start + (i + 1) / 30 - time.time()))
            drag_seconds = time.time() - start
            coarse = page.eval("zerocast.coarseFrames") - coarse_before
            sent = page.eval("Object.keys(zerocast.sent).length") - sent_before
            wasted_before = tiles_after_job_end()
            page.call("Input.dispatchMouseEvent", type="mouseReleased", x=x, y=y, button="left",
                      clickCount=1)
            side = 256 // divisor
            print(f"drag, coarse {side}x{side}: {sent} cameras sent, {coarse} coarse frames drawn "
                  f"in {drag_seconds:.2f} s ({coarse / drag_seconds:.1f} per second)")
            assert coarse >= 1, "no coarse frame during the drag: " + page.eval(
                "JSON.stringify([zerocast.frames.slice(-3), location.hash, zerocast.lastSeq])")
            page.wait(f"zerocast.refinedFrames > {refined_before} && "
                      "zerocast.frames[zerocast.frames.length - 1].seq === zerocast.lastSeq && "
                      "zerocast.frames[zerocast.frames.length - 1].refined")
            check_latest_frame(f"after_drag_{divisor}")
            time.sleep(2.5)  # results already under way still arrive; revoked tiles are dropped
            print(f"after the drag stopped the master counted "
                  f"{tiles_after_job_end() - wasted_before:.0f} tile results for ended jobs "
                  f"(a coarse frame has {((side + 15) // 16) ** 2} tiles)")
            hash_ = page.eval("location.hash")
            assert "azimuth=" in hash_ and "volume=head" in hash_, hash_

        # 1. The login URL with a camera in the fragment: the refined frame at once.
        page.call("Page.navigate", url=login + "#volume=head&azimuth=30&elevation=10&zoom=1.2"
                  "&tf=auto&size=256")
        page.wait("window.zerocast && zerocast.refinedFrames >= 1")
        first = page.eval("zerocast.frames[zerocast.frames.length - 1]")
        print(f"first refined frame: {first['width']}x{first['height']} in {first['ms']:.0f} ms "
              "(camera sent to last tile drawn)")
        check_latest_frame("fragment")
        assert page.eval("location.pathname") == "/", page.eval("location.href")

        # 2. 5-second drags at 30 moves per second, coarse frames at a quarter and an eighth
        # of the side: coarse frames while it moves, then the refined frame of the final camera.
        for divisor in (4, 8):
            page.eval(f"location.hash = location.hash.replace(/&coarse=\\d+/, '') + "
                      f"'&coarse={divisor}'")
            page.wait("zerocast.frames[zerocast.frames.length - 1].seq === zerocast.lastSeq")
            drag(divisor)
        # Figures, printed (the tests check no time): the page's refined frames, camera sent to
        # last tile drawn, against `zerocast render --master` of the same cameras, same run.
        page_ms, cli_ms = [], []
        for azimuth in (0, 45, 90, 135, 180):
            done = page.eval("zerocast.refinedFrames")
            page.eval(f"location.hash = '#volume=head&azimuth={azimuth}&elevation=10&zoom=1.2"
                      "&tf=auto&size=256'")
            page.wait(f"zerocast.refinedFrames > {done}")
            page_ms.append(page.eval("zerocast.frames[zerocast.frames.length - 1].ms"))
            begin = time.time()
            subprocess.run([zerocast, "render", "head", "--master", farm, "--size", "256x256",
                            "--azimuth", str(azimuth), "--elevation", "10", "--zoom", "1.2",
                            "-o", os.path.join(work, "cli.png")], check=True, capture_output=True)
            cli_ms.append(1000 * (time.time() - begin))
        median = lambda v: sorted(v)[len(v) // 2]
        print(f"refined 256x256 frames: page median {median(page_ms):.0f} ms, `zerocast render "
              f"--master` median {median(cli_ms):.0f} ms (whole command), ratio "
              f"{median(page_ms) / median(cli_ms):.2f}")

        # 3. A worker leaves while the page is open: the next frame renders on the other.
        workers[1].send_signal(signal.SIGTERM)
        workers[1].wait(10)
        until("worker left", lambda: "w2 left" in read("master.log"))
        refined_before = page.eval("zerocast.refinedFrames")
        page.eval("location.hash = '#volume=head&view=left&zoom=1&tf=auto&size=256'")
        page.wait(f"zerocast.refinedFrames > {refined_before}")
        check_latest_frame("one_worker")
        page.wait("document.querySelectorAll('#workers tr').length === 1 && "
                  "!document.getElementById('workers').textContent.includes('w2')", 10)

        os.makedirs(artifacts, exist_ok=True)
        shot = page.call("Page.captureScreenshot", format="png")["data"]
        path = os.path.join(artifacts, "live_page.png")
        open(path, "wb").write(base64.b64decode(shot))
        print("screenshot: " + path)
        print("PASS")
    finally:
        for p in reversed(procs):
            if p.poll() is None:
                p.terminate()
                try:
                    p.wait(10)
                except subprocess.TimeoutExpired:
                    p.kill()
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
