#!/usr/bin/env python3
"""Writes hand-made broken inputs into tests/fuzz/corpus/{features,objectdb}: bad-NAME plus
bad-NAME.expect (lines the reader's message must contain: file, byte offset, what). Each is
derived from a seed that our own writers made (seed-*, see README.md), by editing bytes at
offsets that follow formats/features/README.md and formats/objectdb/README.md. Run from
tests/fuzz after update_seeds.sh; fuzz_<target>_replay checks every case."""
import math, os, random, struct

def load(target, name):
    return bytearray(open(os.path.join("corpus", target, name), "rb").read())

def put(b, at, fmt, value):
    struct.pack_into("<" + fmt, b, at, value)

def case(target, name, data, *expect):
    path = os.path.join("corpus", target, "bad-" + name)
    open(path, "wb").write(bytes(data))
    open(path + ".expect", "w").write("\n".join(expect) + "\n")

# ---- features, selector byte 0 (FEAT) and 1 (NCLD); offsets below are file offsets (the
# selector is the byte before offset 0). FEAT: header 32, camera record (u64 size + 40) to 80,
# keyframe count at 80, keyframe 0 record at 88 (body at 96: node id, stamp 104, frame index 112,
# keypoint count 120, keypoints of 69 bytes from 128), keyframe 1 record at 266 (node id 274).
S = 1  # selector byte
feat = load("features", "seed-features.feat")
b = feat[:]; b[S + 4] = 2
case("features", "features-unknown-major.feat", b, "fuzz.feat: offset 4", "major version 2")
b = feat[:]; put(b, S + 40, "i", 1000000)
case("features", "features-absurd-image-size.feat", b, "fuzz.feat: offset 40", "image size 1000000x480")
b = feat[:]; put(b, S + 80, "Q", 10**9)
case("features", "features-billion-keyframes.feat", b, "fuzz.feat: offset 80", "keyframe count")
b = feat[:]; put(b, S + 120, "Q", 10**9)
case("features", "features-billion-keypoints.feat", b, "fuzz.feat: offset 120", "keypoint count")
b = feat[:]; put(b, S + 274, "q", 3)
case("features", "features-duplicated-node-id.feat", b,
     "fuzz.feat: offset 274: node id 3 is not greater than the previous one")
b = feat[:]; put(b, S + 104, "d", math.inf)
case("features", "features-inf-stamp.feat", b, "fuzz.feat: offset 104: stamp is not finite")
b = feat[:]; put(b, S + 128 + 57, "f", math.nan)
case("features", "features-nan-point.feat", b, "fuzz.feat: offset 185: point x is not finite")
rng = random.Random(9)
b = feat[:S + 32] + bytearray(rng.randrange(256) for _ in range(len(feat) - S - 32))
case("features", "features-garbage.feat", b, "fuzz.feat: offset 32: camera record of")
# NCLD: header 32, record (u64 size + node id 40, stamp 48, voxel 56) to 60, point count at 60,
# points of 15 bytes from 68.
ncl = load("features", "seed-cloud.ncl")
b = ncl[:]; b[S + 4] = 9
case("features", "cloud-unknown-major.ncl", b, "fuzz.ncl: offset 4", "major version 9")
b = ncl[:]; put(b, S + 60, "Q", 10**9)
case("features", "cloud-billion-points.ncl", b, "fuzz.ncl: offset 60", "1000000000")
b = ncl[:]; put(b, S + 68 + 4, "f", math.nan)
case("features", "cloud-nan-point.ncl", b, "fuzz.ncl: offset 72: point y is not finite")
b = ncl[:]; put(b, S + 40, "q", -4)
case("features", "cloud-negative-node-id.ncl", b, "fuzz.ncl: offset 40: node id is negative")
b = ncl[:]; b[S + 8:S + 12] = b"FEAT"
case("features", "cloud-wrong-kind.ncl", b, "fuzz.ncl: offset 8", "NCLD")

# ---- objectdb (no selector). Header 32, settings record to 107 (u64 size 67), object count at
# 107, object record at 115 (body at 123: name "box" 123, alias count 130, alias 134, width_m
# 144, height_m 152, depth_m 160, view count 168, view record 176).
odb = load("objectdb", "seed-objects.odb")
b = odb[:]; b[4] = 3
case("objectdb", "objects-unknown-major.odb", b, "fuzz.odb: offset 4", "major version 3")
b = odb[:]; put(b, 107, "Q", 10**9)
case("objectdb", "objects-billion-objects.odb", b, "fuzz.odb: offset 107", "object count")
b = odb[:]; put(b, 168, "Q", 10**9)
case("objectdb", "objects-billion-views.odb", b, "fuzz.odb: offset 168", "view count")
b = odb[:]; put(b, 144, "d", math.nan)
case("objectdb", "objects-nan-size.odb", b, "fuzz.odb: offset 144: physical size is not finite")
b = odb[:]; put(b, 152, "d", -math.inf)
case("objectdb", "objects-inf-size.odb", b, "fuzz.odb: offset 152: physical size is not finite")
# Two copies of the object record: the name "box" twice.
record = odb[115:]
b = odb[:115] + record + record
put(b, 107, "Q", 2)
put(b, 24, "Q", len(b) - 32)
case("objectdb", "objects-duplicated-name.odb", b, "fuzz.odb: offset " + str(115 + len(record) + 8) + ': object name "box" appears twice')
rng = random.Random(10)
b = odb[:32] + bytearray(rng.randrange(256) for _ in range(len(odb) - 32))
case("objectdb", "objects-garbage.odb", b, "fuzz.odb: offset 32: feature settings of")
