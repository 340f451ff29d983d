#!/usr/bin/env python3
"""Writes a small u8 test volume (a soft ball with a denser core) as OUT.raw and its JSON
sidecar OUT.raw.json, for the deployment tests."""
import json
import sys

out = sys.argv[1]
nx, ny, nz = 32, 28, 24
data = bytearray()
for z in range(nz):
    for y in range(ny):
        for x in range(nx):
            d = ((x - 15.5) / 12) ** 2 + ((y - 13.5) / 10) ** 2 + ((z - 11.5) / 9) ** 2
            data.append(0 if d > 1 else 255 if d < 0.2 else int(200 * (1 - d)) + 20)
with open(out, "wb") as f:
    f.write(data)
with open(out + ".json", "w") as f:
    json.dump({"dims": [nx, ny, nz], "type": "u8", "spacing": [1, 1, 1]}, f)
