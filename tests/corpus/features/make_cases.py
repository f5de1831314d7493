#!/usr/bin/env python3
"""Writes the extract-folder cases of tests/corpus/features (read by strata-match --sensor visual):
a tiny valid folder (valid/: manifest.json, features.feat with 2 keyframes of 2 keypoints,
clouds/000003.ncl and 000004.ncl) and one broken copy per case with its .expect. The binary files
come from the fuzz seeds that our writers made (tests/fuzz/corpus/features/seed-*, selector byte
dropped); byte offsets follow formats/features/README.md. Run from this folder."""
import copy, hashlib, json, math, os, random, shutil, struct

SEEDS = os.path.join("..", "..", "fuzz", "corpus", "features")
FEAT = bytearray(open(os.path.join(SEEDS, "seed-features.feat"), "rb").read()[1:])
CLOUD3 = bytearray(open(os.path.join(SEEDS, "seed-cloud.ncl"), "rb").read()[1:])
CLOUD4 = CLOUD3[:]
struct.pack_into("<q", CLOUD4, 40, 4)  # node id
struct.pack_into("<d", CLOUD4, 48, 11.0)  # stamp
MANIFEST = {
    "format": "strata.features", "version": 1,
    "producer": {"tool": "make_cases.py", "version": "0.1.0"},
    "inputs": [], "options": {},
    "units": {"length": "m", "angle": "rad", "time": "s"},
    "frames": {"camera": "optical: z forward, x right, y down"},
    "files": [],
    "base_from_camera": {"translation": [0.0, 0.0, 1.0], "rotation_xyzw": [-0.5, 0.5, -0.5, 0.5]},
}

def put(b, at, fmt, value):
    b = bytearray(b)
    struct.pack_into("<" + fmt, b, at, value)
    return b

def write_case(name, feat=FEAT, manifest=None, listed=None, digest=None, write_manifest=True):
    shutil.rmtree(name, ignore_errors=True)
    os.makedirs(os.path.join(name, "clouds"))
    files = {"features.feat": feat, "clouds/000003.ncl": CLOUD3, "clouds/000004.ncl": CLOUD4}
    for rel, data in files.items():
        if data is not None:
            open(os.path.join(name, rel), "wb").write(bytes(data))
    m = copy.deepcopy(manifest or MANIFEST)
    for role, rel in listed or [("features", "features.feat"), ("cloud", "clouds/000003.ncl"),
                                ("cloud", "clouds/000004.ncl")]:
        data = files.get(rel) or b""
        m["files"].append({"role": role, "path": rel,
                           "sha256": (digest or {}).get(rel, hashlib.sha256(bytes(data)).hexdigest())})
    if write_manifest:
        open(os.path.join(name, "manifest.json"), "w").write(json.dumps(m, indent=2) + "\n")

def expect(name, *lines):
    open(name + ".expect", "w").write("\n".join(lines) + "\n")

write_case("valid")

write_case("no_manifest", write_manifest=False)
expect("no_manifest", "no_manifest/manifest.json: no such file")
m = copy.deepcopy(MANIFEST); m["version"] = 2
write_case("unknown_version", manifest=m)
expect("unknown_version", "unknown_version/manifest.json", "version 2 is not supported")
m = copy.deepcopy(MANIFEST); m["format"] = "strata.log"
write_case("wrong_format", manifest=m)
expect("wrong_format", "wrong_format/manifest.json", "expected 'strata.features'")
write_case("absolute_path", listed=[("features", "/etc/passwd")])
expect("absolute_path", "absolute_path/manifest.json", "'/etc/passwd' is absolute")
write_case("path_escape", listed=[("features", "../valid/features.feat")])
expect("path_escape", "path_escape/manifest.json", "'../valid/features.feat' leaves its folder")
write_case("missing_features", feat=None)
expect("missing_features", "missing_features/features.feat", "no such file")
write_case("changed_features", digest={"features.feat": "0" * 64})
expect("changed_features", "changed_features/features.feat", "SHA-256 differs")
m = copy.deepcopy(MANIFEST); m["base_from_camera"]["rotation_xyzw"] = [0.0, 0.0, 0.0, 2.0]
write_case("bad_base_from_camera", manifest=m)
expect("bad_base_from_camera", "bad_base_from_camera/manifest.json",
       "/base_from_camera/rotation_xyzw is not a unit quaternion")
write_case("manifest_truncated")
text = open("manifest_truncated/manifest.json").read()
open("manifest_truncated/manifest.json", "w").write(text[:len(text) // 2])
expect("manifest_truncated", "manifest_truncated/manifest.json: offset")

# FEAT: header 32, camera record to 80, keyframe count at 80, keyframe 0 body at 96 (node id,
# stamp 104, frame index 112, keypoint count 120, keypoints of 69 bytes from 128), keyframe 1
# body at 274.
write_case("features_truncated", feat=FEAT[:-7])
expect("features_truncated", "features_truncated/features.feat: offset 24", "truncated")
write_case("features_wrong_magic", feat=b"\x89SRT" + FEAT[4:])
expect("features_wrong_magic", "features_wrong_magic/features.feat: offset 0", "magic")
write_case("features_unknown_major", feat=put(FEAT, 4, "B", 2))
expect("features_unknown_major", "features_unknown_major/features.feat: offset 4", "major version 2")
write_case("features_billion_keypoints", feat=put(FEAT, 120, "Q", 10**9))
expect("features_billion_keypoints", "features_billion_keypoints/features.feat: offset 120",
       "keypoint count")
write_case("features_duplicated_node_id", feat=put(FEAT, 274, "q", 3))
expect("features_duplicated_node_id", "features_duplicated_node_id/features.feat: offset 274: "
       "node id 3 is not greater than the previous one")
write_case("features_nan_point", feat=put(FEAT, 128 + 57, "f", math.nan))
expect("features_nan_point", "features_nan_point/features.feat: offset 185: point x is not finite")
write_case("features_inf_stamp", feat=put(FEAT, 104, "d", -math.inf))
expect("features_inf_stamp", "features_inf_stamp/features.feat: offset 104: stamp is not finite")
rng = random.Random(3)
write_case("features_garbage", feat=FEAT[:32] + bytes(rng.randrange(256) for _ in range(len(FEAT) - 32)))
expect("features_garbage", "features_garbage/features.feat: offset 32")
