#!/usr/bin/env bash
# Remakes the fuzz targets' seed corpora in fuzz/corpus/<target>/: a few tiny valid inputs of
# each kind (the fuzzers mutate from there). The .zcv seeds need a built `zerocast`.
#   fuzz/make_corpus.sh BUILD_DIR
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "${1:?usage: make_corpus.sh BUILD_DIR (with bin/zerocast or client/zerocast)}" && pwd)
zerocast=""
for z in "$build/bin/zerocast" "$build/client/zerocast"; do [ -x "$z" ] && zerocast=$z; done
[ -n "$zerocast" ] || { echo "make_corpus: no zerocast in $build" >&2; exit 1; }
corpus="$here/fuzz/corpus"
rm -rf "$corpus"
mkdir -p "$corpus"/{frame,zcv,nifti,nrrd,metaimage,raw_sidecar,transfer_function}
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT

python3 - "$corpus" "$scratch" <<'PY'
import gzip, json, struct, sys, zlib
corpus, scratch = sys.argv[1], sys.argv[2]

def voxels(n, width=1):
    return bytes((i * 37 + 11) % 251 for i in range(n * width))

def put(path, data):
    with open(path, "wb") as f:
        f.write(data)

# NIfTI-1: 348-byte header, 4-byte extension flag, voxels at vox_offset.
def nifti1(dims, datatype, bitpix, data, endian="<", sform=False, extension=b"", gz=False):
    h = bytearray(348)
    struct.pack_into(endian + "i", h, 0, 348)
    struct.pack_into(endian + "8h", h, 40, 3, *dims, 1, 1, 1, 1)
    struct.pack_into(endian + "hh", h, 70, datatype, bitpix)
    struct.pack_into(endian + "8f", h, 76, 1.0, 1.5, 1.0, 2.0, 1, 1, 1, 1)
    vox_offset = 352 + len(extension)
    struct.pack_into(endian + "f", h, 108, float(vox_offset))
    struct.pack_into(endian + "ff", h, 112, 1.0, 0.0)
    h[123] = 2
    if sform:
        struct.pack_into(endian + "hh", h, 252, 1, 1)
        struct.pack_into(endian + "3f", h, 256, 0.0, 0.0, 0.0)
        struct.pack_into(endian + "12f", h, 280, -1.5, 0, 0, 10, 0, 1, 0, -5, 0, 0, 2, 3)
    h[344:348] = b"n+1\0"
    flag = bytes([1 if extension else 0, 0, 0, 0])
    out = bytes(h) + flag + extension + data
    return gzip.compress(out, mtime=0) if gz else out

d = (4, 3, 2)
put(f"{corpus}/nifti/u8.nii", nifti1(d, 2, 8, voxels(24)))
put(f"{corpus}/nifti/i16_big_sform.nii", nifti1(d, 4, 16, voxels(24, 2), ">", sform=True))
put(f"{corpus}/nifti/f32.nii", nifti1(d, 16, 32, struct.pack("<24f", *[i * 0.5 for i in range(24)])))
put(f"{corpus}/nifti/rgb.nii", nifti1(d, 128, 24, voxels(24, 3)))
ext = struct.pack("<ii", 16, 6) + b"comment\0"
put(f"{corpus}/nifti/extension.nii", nifti1(d, 512, 16, voxels(24, 2), extension=ext))
put(f"{corpus}/nifti/u8.nii.gz", nifti1(d, 2, 8, voxels(24), gz=True))

def nrrd(fields, data):
    lines = "".join(f"{k}{v}\n" if k.endswith(":=") else f"{k}: {v}\n" for k, v in fields)
    return ("NRRD0004\n" + lines + "\n").encode() + data

base = [("type", "uchar"), ("dimension", "3"), ("sizes", "4 3 2"), ("encoding", "raw")]
put(f"{corpus}/nrrd/u8.nrrd", nrrd(base + [("spacings", "1 1.5 2")], voxels(24)))
put(f"{corpus}/nrrd/short_lps.nrrd", nrrd(
    [("type", "short"), ("dimension", "3"), ("sizes", "4 3 2"), ("endian", "big"),
     ("encoding", "raw"), ("space", "left-posterior-superior"),
     ("space directions", "(1,0,0) (0,1.5,0) (0,0,2)"), ("space origin", "(1,2,3)"),
     ("byte skip", "-1")], voxels(24, 2)))
put(f"{corpus}/nrrd/float_gzip.nrrd", nrrd(
    [("type", "float"), ("dimension", "3"), ("sizes", "4 3 2"), ("encoding", "gzip"),
     ("kinds", "domain domain domain")],
    gzip.compress(struct.pack("<24f", *range(24)), mtime=0)))
put(f"{corpus}/nrrd/rgb.nrrd", nrrd(
    [("type", "uchar"), ("dimension", "4"), ("sizes", "3 4 3 2"), ("encoding", "raw")],
    voxels(24, 3)))
put(f"{corpus}/nrrd/4d.nrrd", nrrd(
    [("type", "ushort"), ("dimension", "4"), ("sizes", "4 3 2 2"), ("encoding", "raw"),
     ("key:=", "value"), ("rescale_slope:=", "2"), ("rescale_intercept:=", "-5")], voxels(48, 2)))

def mha(fields, data):
    return "".join(f"{k} = {v}\n" for k, v in fields).encode() + data

put(f"{corpus}/metaimage/u8.mha", mha(
    [("ObjectType", "Image"), ("NDims", "3"), ("DimSize", "4 3 2"), ("ElementType", "MET_UCHAR"),
     ("ElementSpacing", "1 1.5 2"), ("ElementDataFile", "LOCAL")], voxels(24)))
put(f"{corpus}/metaimage/short_matrix.mha", mha(
    [("ObjectType", "Image"), ("NDims", "3"), ("BinaryDataByteOrderMSB", "True"),
     ("TransformMatrix", "0 1 0 1 0 0 0 0 1"), ("Offset", "1 2 3"), ("DimSize", "4 3 2"),
     ("ElementType", "MET_SHORT"), ("ElementDataFile", "LOCAL")], voxels(24, 2)))
put(f"{corpus}/metaimage/float_zlib.mha", mha(
    [("NDims", "3"), ("DimSize", "4 3 2"), ("ElementType", "MET_FLOAT"),
     ("CompressedData", "True"), ("AnatomicalOrientation", "RAI"), ("ElementDataFile", "LOCAL")],
    zlib.compress(struct.pack("<24f", *range(24)))))
put(f"{corpus}/metaimage/rgb_4d.mha", mha(
    [("NDims", "4"), ("DimSize", "2 2 2 2"), ("ElementType", "MET_UCHAR"),
     ("ElementNumberOfChannels", "3"), ("HeaderSize", "-1"), ("ElementDataFile", "LOCAL")],
    voxels(16, 3)))

# Raw sidecars for the fuzzer's fixed 64-byte data file.
sidecars = {
    "u8": {"dims": [4, 4, 4], "type": "u8", "spacing": [1, 1.5, 2]},
    "u16_big": {"dims": [2, 4, 4], "type": "u16", "endian": "big", "rescale_slope": 2,
                "rescale_intercept": -10},
    "f32": {"dims": [4, 2, 2], "type": "f32"},
    "oriented": {"dims": [4, 4, 4], "type": "u8",
                 "orientation": [0, 1, 0, 5, -1, 0, 0, 3, 0, 0, 2, 1, 0, 0, 0, 1]},
}
for name, s in sidecars.items():
    put(f"{corpus}/raw_sidecar/{name}.json", json.dumps(s).encode())

tfs = {
    "ramp": {"points": [[0, 0, 0, 0, 0], [100, 1, 0.5, 0.2, 0.8]]},
    "shaded": {"points": [[-1000, 0, 0, 0, 0], [300, 1, 1, 0.9, 0.3], [300, 1, 0, 0, 1]],
               "shade": True, "ambient": 0.2, "diffuse": 0.6, "specular": 0.4, "shininess": 40,
               "name": "step", "comment": "equal values make a step"},
    "single": {"points": [[5, 0.1, 0.2, 0.3, 0.4]]},
}
for name, t in tfs.items():
    put(f"{corpus}/transfer_function/{name}.json", json.dumps(t).encode())
put(f"{scratch}/ramp.json", json.dumps(tfs["ramp"]).encode())

# Raw volumes (with sidecars) for the .zcv seeds.
put(f"{scratch}/u16.raw", b"".join(((i * 7919) % 4000).to_bytes(2, "little")
                                   for i in range(20 * 18 * 17)))
put(f"{scratch}/u16.json", json.dumps({"dims": [20, 18, 17], "type": "u16"}).encode())
put(f"{scratch}/small.raw", voxels(10 * 9 * 8, 2))
put(f"{scratch}/small.json", json.dumps({"dims": [10, 9, 8], "type": "u16"}).encode())
put(f"{scratch}/rgb.raw", voxels(9 * 8 * 7, 3))
put(f"{scratch}/rgb.json", json.dumps({"dims": [9, 8, 7], "type": "u8", "channels": 3}).encode())
PY

# Frames: the 4-byte big-endian length, then an Envelope.
frame() {  # NAME TEXT_PROTO
  protoc --proto_path="$here/proto" --encode=zc.proto.Envelope "$here/proto/zerocast.proto" \
    <<<"$2" >"$scratch/body"
  python3 -c 'import struct,sys; b=open(sys.argv[1],"rb").read(); open(sys.argv[2],"wb").write(struct.pack(">I",len(b))+b)' \
    "$scratch/body" "$corpus/frame/$1"
}
frame heartbeat 'heartbeat { sent_unix_ms: 1766345000000 tiles_dropped: 2 jobs_held: 1 }'
frame error 'error { code: ERROR_UNSPECIFIED message: "volume not found" job_id: 7 }'
frame hello 'hello { protocol_version: 6 role: ROLE_WORKER name: "w1" host: "h" cores: 2 threads: 2 cached_volumes: "0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef" }'
frame job_submit 'job_submit { volume: "head" width: 64 height: 48 azimuth: 30 elevation: 10 zoom: 1 transfer_function_json: "{\"points\": [[0, 0, 0, 0, 0], [100, 1, 1, 1, 1]]}" step: 0.5 ert: 0.98 tile_width: 32 tile_height: 16 pixel_format: PIXEL_FORMAT_UINT8 }'
frame job_submit_preset 'job_submit { volume: "head" width: 8 height: 8 zoom: 2 perspective_fov: 30 transfer_function_json: "preset:ct-bone" step: 1 ert: 1 alpha: true tile_width: 8 tile_height: 8 }'

# .zcv: lossy (both predictors) and lossless u16, lossy RGB.
compress() {  # INPUT OUTPUT FLAGS...
  local input=$1 output=$2
  shift 2
  "$zerocast" compress "$scratch/$input" -o "$corpus/zcv/$output" --quiet "$@"
}
compress u16.raw u16_lifting.zcv --target 0.05
compress u16.raw u16_haar.zcv --target 0.05 --predictor none
compress small.raw u16_lossless.zcv --target 100%
compress rgb.raw rgb.zcv --target 0.1
du -sh "$corpus"/* >&2
