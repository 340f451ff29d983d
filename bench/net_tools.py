#!/usr/bin/python3
"""Small network tools for the emulated cluster (bench/netns_farm.sh).

  net_tools.py relay LISTEN_HOST LISTEN_PORT TO_HOST TO_PORT DELAY_MS [JITTER_MS]
      A TCP relay that holds every chunk for DELAY_MS (± JITTER_MS, order kept) in each
      direction: the latency this kernel's missing netem would add.
  net_tools.py send HOST PORT FILE
      Listens on HOST:PORT and sends FILE to the first connection (the plain socket copy).
  net_tools.py recv HOST PORT
      Connects, reads to EOF, prints "BYTES SECONDS".
"""
import asyncio
import random
import socket
import sys
import time


async def pump(reader, writer, delay, jitter):
    queue = asyncio.Queue()
    last_due = 0.0

    async def deliver():
        while True:
            due, data = await queue.get()
            wait = due - time.monotonic()
            if wait > 0:
                await asyncio.sleep(wait)
            if data is None:
                writer.close()
                return
            writer.write(data)
            await writer.drain()

    task = asyncio.create_task(deliver())
    try:
        while True:
            data = await reader.read(1 << 16)
            # In order: a chunk is never due before the one ahead of it.
            last_due = max(last_due, time.monotonic() + delay + random.uniform(-jitter, jitter))
            await queue.put((last_due, data or None))
            if not data:
                break
    finally:
        await task


async def relay(listen_host, listen_port, to_host, to_port, delay, jitter):
    async def on_client(cr, cw):
        try:
            sr, sw = await asyncio.open_connection(to_host, to_port)
        except OSError:
            cw.close()
            return
        for w in (cw, sw):
            w.get_extra_info("socket").setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        await asyncio.gather(pump(cr, sw, delay, jitter), pump(sr, cw, delay, jitter),
                             return_exceptions=True)

    server = await asyncio.start_server(on_client, listen_host, listen_port)
    async with server:
        await server.serve_forever()


def send(host, port, path):
    with socket.create_server((host, port)) as s:
        conn, _ = s.accept()
        with conn, open(path, "rb") as f:
            conn.sendfile(f)


def recv(host, port):
    with socket.create_connection((host, port)) as s:
        t0 = time.monotonic()
        n = 0
        while True:
            b = s.recv(1 << 20)
            if not b:
                break
            n += len(b)
        print(n, time.monotonic() - t0)


def main():
    cmd = sys.argv[1] if len(sys.argv) > 1 else ""
    if cmd == "relay" and len(sys.argv) in (7, 8):
        jitter = float(sys.argv[7]) / 1e3 if len(sys.argv) == 8 else 0.0
        asyncio.run(relay(sys.argv[2], int(sys.argv[3]), sys.argv[4], int(sys.argv[5]),
                          float(sys.argv[6]) / 1e3, jitter))
    elif cmd == "send" and len(sys.argv) == 5:
        send(sys.argv[2], int(sys.argv[3]), sys.argv[4])
    elif cmd == "recv" and len(sys.argv) == 4:
        recv(sys.argv[2], int(sys.argv[3]))
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main()
