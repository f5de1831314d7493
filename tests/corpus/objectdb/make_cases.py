#!/usr/bin/env python3
"""Writes the object-database cases of tests/corpus/objectdb (read by strata-label --db): a tiny
RGB-D log without frames (log/: camera calibration, odometry, an empty rgbd index) and its
trajectory, a valid database folder (valid/: manifest.json + objects.odb, the fuzz seed our
writer made) and one broken database (folder or .odb file) per case with its .expect. Byte
offsets follow formats/objectdb/README.md (see tests/fuzz/make_bad_cases.py). Run from here."""
import copy, hashlib, json, math, os, shutil, struct

ODB = bytearray(open(os.path.join("..", "..", "fuzz", "corpus", "objectdb", "seed-objects.odb"), "rb").read())
ODOM = "# strata.odometry 1\n1.000000 0 0 0\n1.100000 0.05 0 0.01\n1.200000 0.1 0 0.02\n"
GT = "# strata.trajectory 1\n1.000000 0 0 0 0 0 0 1\n1.100000 0.05 0 0 0 0 0 1\n1.200000 0.1 0 0 0 0 0 1\n"
RGBD = "# strata.rgbd_index 1\n"
LOG = {
    "format": "strata.log", "version": 1,
    "producer": {"tool": "make_cases.py", "version": "0.1.0"},
    "inputs": [], "options": {},
    "units": {"length": "m", "angle": "rad", "time": "s"}, "frames": {}, "files": [],
    "name": "corpus", "source": "test",
    "sensors": {"odometry": True, "laser": False, "rgbd": True, "ground_truth": True},
    "calibration": {"camera": {"width": 64, "height": 48, "fx": 50.0, "fy": 50.0, "cx": 31.5,
                               "cy": 23.5, "depth_scale": 1000.0, "depth_max_m": 4.5,
                               "base_from_camera": {"translation": [0.0, 0.0, 1.0],
                                                    "rotation_xyzw": [-0.5, 0.5, -0.5, 0.5]}}},
    "counts": {"odometry": 3, "scans": 0, "rgbd_frames": 0},
}
DB = {"format": "strata.objectdb", "version": 1,
      "producer": {"tool": "make_cases.py", "version": "0.1.0"}, "files": []}

def sha(data):
    return hashlib.sha256(bytes(data)).hexdigest()

shutil.rmtree("log", ignore_errors=True); os.makedirs("log")
files = {"odometry.txt": ODOM, "rgbd.txt": RGBD, "groundtruth.tum": GT}
m = copy.deepcopy(LOG)
for role, rel in [("odometry", "odometry.txt"), ("rgbd_index", "rgbd.txt"), ("groundtruth", "groundtruth.tum")]:
    open(os.path.join("log", rel), "w").write(files[rel])
    m["files"].append({"role": role, "path": rel, "sha256": sha(files[rel].encode())})
open("log/manifest.json", "w").write(json.dumps(m, indent=2) + "\n")
open("trajectory.tum", "w").write(GT)

def put(b, at, fmt, value):
    b = bytearray(b)
    struct.pack_into("<" + fmt, b, at, value)
    return b

def folder(name, odb=ODB, path="objects.odb", digest=None, manifest=None, write_manifest=True):
    shutil.rmtree(name, ignore_errors=True); os.makedirs(name)
    if odb is not None:
        open(os.path.join(name, "objects.odb"), "wb").write(bytes(odb))
    m = copy.deepcopy(manifest or DB)
    m["files"].append({"role": "objects", "path": path, "sha256": digest or sha(odb or b"")})
    if write_manifest:
        open(os.path.join(name, "manifest.json"), "w").write(json.dumps(m, indent=2) + "\n")

def file_case(name, data):
    open(name + ".odb", "wb").write(bytes(data))

def expect(name, *lines):
    open(name + ".expect", "w").write("\n".join(lines) + "\n")

folder("valid")
folder("no_manifest", write_manifest=False)
expect("no_manifest", "no_manifest: not a built object database (no manifest.json)")
m = copy.deepcopy(DB); m["version"] = 4
folder("unknown_version", manifest=m)
expect("unknown_version", "unknown_version/manifest.json", "version 4 is not supported")
folder("path_escape", path="../valid/objects.odb")
expect("path_escape", "path_escape/manifest.json", "'../valid/objects.odb' leaves its folder")
folder("absolute_path", path="/etc/hostname")
expect("absolute_path", "absolute_path/manifest.json", "'/etc/hostname' is absolute")
folder("missing_file", odb=None)
expect("missing_file", "missing_file/objects.odb: no such file")
folder("changed_file", digest="0" * 64)
expect("changed_file", "changed_file/objects.odb: SHA-256 differs")
# Header 32, settings record to 107, object count at 107, object record at 115 (name 123, width_m
# 144, height_m 152, view count 168).
folder("truncated", odb=ODB[:-9])
expect("truncated", "truncated/objects.odb: offset 24", "truncated")
file_case("wrong_magic", b"\x89SRT" + ODB[4:])
expect("wrong_magic", "wrong_magic.odb: offset 0", "magic")
file_case("unknown_major", put(ODB, 4, "B", 2))
expect("unknown_major", "unknown_major.odb: offset 4", "major version 2")
file_case("billion_objects", put(ODB, 107, "Q", 10**9))
expect("billion_objects", "billion_objects.odb: offset 107", "object count")
file_case("nan_size", put(ODB, 144, "d", math.nan))
expect("nan_size", "nan_size.odb: offset 144: physical size is not finite")
record = ODB[115:]
dup = ODB[:115] + record + record
dup = put(put(dup, 107, "Q", 2), 24, "Q", len(dup) - 32)
file_case("duplicated_name", dup)
expect("duplicated_name", "duplicated_name.odb: offset " + str(115 + len(record) + 8) + ': object name "box" appears twice')
