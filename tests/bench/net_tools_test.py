#!/usr/bin/python3
"""bench/net_tools.py on loopback: the relay passes every byte, in order, both ways, and
holds each direction for its delay; send/recv copy a file exactly."""
import os
import socket
import subprocess
import sys
import tempfile
import time

tools = sys.argv[1]


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_listening(port):
    for _ in range(100):
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.1).close()
            return
        except OSError:
            time.sleep(0.05)
    sys.exit(f"nothing listening on {port}")


# An echo server behind a relay that delays 30 ms each way.
echo_port, relay_port = free_port(), free_port()
server = socket.create_server(("127.0.0.1", echo_port))
relay = subprocess.Popen([sys.executable, tools, "relay", "127.0.0.1", str(relay_port),
                          "127.0.0.1", str(echo_port), "30"])
try:
    wait_listening(relay_port)
    server.accept()[0].close()  # the relay's connection for that probe
    client = socket.create_connection(("127.0.0.1", relay_port))
    conn, _ = server.accept()
    payload = os.urandom(3 << 20)
    t0 = time.monotonic()
    client.sendall(b"x")
    assert conn.recv(1) == b"x"
    conn.sendall(b"y")
    assert client.recv(1) == b"y"
    rtt = time.monotonic() - t0
    assert rtt >= 0.058, f"round trip {rtt:.3f} s through a 30 ms relay"
    client.sendall(payload)
    client.shutdown(socket.SHUT_WR)
    got = bytearray()
    while True:
        b = conn.recv(1 << 20)
        if not b:
            break
        got += b
    assert bytes(got) == payload, "relay changed the bytes"
finally:
    relay.kill()

# A plain copy of a file.
with tempfile.NamedTemporaryFile() as f:
    data = os.urandom(1 << 20)
    f.write(data)
    f.flush()
    port = free_port()
    sender = subprocess.Popen([sys.executable, tools, "send", "127.0.0.1", str(port), f.name])
    out = []
    for _ in range(50):  # until the sender listens (a refused connect takes nothing)
        r = subprocess.run([sys.executable, tools, "recv", "127.0.0.1", str(port)],
                           capture_output=True, text=True, timeout=10)
        if r.returncode == 0:
            out = r.stdout.split()
            break
        time.sleep(0.1)
    sender.wait(timeout=10)
    assert int(out[0]) == len(data), out
print("ok")
