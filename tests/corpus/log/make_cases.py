#!/usr/bin/env python3
"""Writes the log cases of tests/corpus/log: a tiny valid log (valid/, 3 beams, 3 scans) and one
broken copy per case with its .expect. The files follow formats/log/README.md; run from this
folder. The valid log must pass strata-rasterize (corpus_test checks it)."""
import copy, hashlib, json, os, shutil, struct

HEADER = b"\x89STR\x01\r\n\x1a"

def scans_bin(beams, scans, major=1, count=None, magic=None):
    payload = struct.pack("<IQ", beams, len(scans) if count is None else count)
    for stamp, ranges in scans:
        payload += struct.pack("<d", stamp) + b"".join(struct.pack("<f", r) for r in ranges)
    head = (magic or b"\x89STR") + bytes([major]) + b"\r\n\x1a" + b"SCAN" + struct.pack("<HHIIQ", 0, 0, 32, 0, len(payload))
    return head + payload

INF = float("inf")
SCANS = [(1.05, [1.0, INF, 2.5]), (1.15, [1.5, 1.25, 3.0]), (1.25, [1.5, 1.25, 3.0])]
ODOM = "# strata.odometry 1\n1.000000 0 0 0\n1.100000 0.05 0 0.01\n1.200000 0.1 0 0.02\n1.300000 0.15 0 0.03\n"
GT = "# strata.trajectory 1\n1.050000 0 0 0 0 0 0 1\n1.150000 0.05 0 0 0 0 0 1\n1.250000 0.1 0 0 0 0 0 1\n"
MANIFEST = {
    "format": "strata.log", "version": 1,
    "producer": {"tool": "make_cases.py", "version": "0.1.0"},
    "inputs": [], "options": {},
    "units": {"length": "m", "angle": "rad", "time": "s"},
    "frames": {},
    "files": [],
    "name": "corpus", "source": "test",
    "sensors": {"odometry": True, "laser": True, "rgbd": False, "ground_truth": True},
    "calibration": {"laser": {"base_from_laser": {"x": 0.0, "y": 0.0, "yaw": 0.0},
                              "mount_height_m": 0.3, "beam_count": 3, "angle_min_rad": -0.5,
                              "angle_increment_rad": 0.5, "range_min_m": 0.05, "range_max_m": 5.0}},
    "counts": {"odometry": 4, "scans": 3, "rgbd_frames": 0},
}

def write_log(name, files=None, manifest=None, listed=None, skip_digest=()):
    files = dict(files or {"odometry.txt": ODOM.encode(), "scans.bin": scans_bin(3, SCANS),
                           "groundtruth.tum": GT.encode()})
    shutil.rmtree(name, ignore_errors=True)
    os.makedirs(name)
    for rel, data in files.items():
        if data is not None:
            open(os.path.join(name, rel), "wb").write(data)
    m = copy.deepcopy(manifest or MANIFEST)
    if not m.get("files"):
        roles = listed or [("odometry", "odometry.txt"), ("scans", "scans.bin"), ("groundtruth", "groundtruth.tum")]
        for role, rel in roles:
            data = files.get(os.path.basename(rel)) or b""
            m["files"].append({"role": role, "path": rel, "sha256": hashlib.sha256(data).hexdigest()})
    open(os.path.join(name, "manifest.json"), "w").write(json.dumps(m, indent=2) + "\n")

def expect(name, *lines):
    open(name + ".expect", "w").write("\n".join(lines) + "\n")

def base_files(**changes):
    f = {"odometry.txt": ODOM.encode(), "scans.bin": scans_bin(3, SCANS), "groundtruth.tum": GT.encode()}
    f.update(changes)
    return f

write_log("valid")
open("trajectory.tum", "w").write(GT)

os.makedirs("no_manifest", exist_ok=True); open("no_manifest/odometry.txt", "w").write(ODOM)
expect("no_manifest", "no_manifest/manifest.json: no such file")
m = copy.deepcopy(MANIFEST); m["version"] = 3
write_log("unknown_version", manifest=m); expect("unknown_version", "unknown_version/manifest.json", "version 3")
write_log("scans_truncated", base_files(**{"scans.bin": scans_bin(3, SCANS)[:-5]}))
expect("scans_truncated", "scans_truncated/scans.bin: offset 24", "truncated")
write_log("scans_wrong_magic", base_files(**{"scans.bin": scans_bin(3, SCANS, magic=b"\x89SRT")}))
expect("scans_wrong_magic", "scans_wrong_magic/scans.bin: offset 0", "magic")
write_log("scans_unknown_major", base_files(**{"scans.bin": scans_bin(3, SCANS, major=2)}))
expect("scans_unknown_major", "scans_unknown_major/scans.bin: offset 4", "major version 2")
write_log("scans_billion", base_files(**{"scans.bin": scans_bin(3, SCANS, count=10**9)}))
expect("scans_billion", "scans_billion/scans.bin: offset 36", "1000000000")
write_log("scans_wrong_beam_count", base_files(**{"scans.bin": scans_bin(4, [(s, r + [1.0]) for s, r in SCANS])}))
expect("scans_wrong_beam_count", "scans_wrong_beam_count/scans.bin: offset 32: beam count 4 differs from the manifest's 3")
write_log("scans_nan", base_files(**{"scans.bin": scans_bin(3, [SCANS[0], (1.15, [1.0, float("nan"), 1.0]), SCANS[2]])}))
expect("scans_nan", "scans_nan/scans.bin: offset 76: scan 1 beam 1: range nan is invalid")
write_log("scans_backwards", base_files(**{"scans.bin": scans_bin(3, [SCANS[1], SCANS[0], SCANS[2]])}))
expect("scans_backwards", "scans_backwards/scans.bin: offset 64: scan 1 stamp 1.050000000 is not after")
write_log("odometry_backwards", base_files(**{"odometry.txt": ODOM.replace("1.200000", "1.050000").replace("1.100000", "1.200000").encode()}))
expect("odometry_backwards", "odometry_backwards/odometry.txt:4: stamp 1.050000000 is not after")
write_log("odometry_nan", base_files(**{"odometry.txt": ODOM.replace("0.05 0 0.01", "nan 0 0.01").encode()}))
expect("odometry_nan", "odometry_nan/odometry.txt:3:", "nan")
write_log("odometry_unknown_version", base_files(**{"odometry.txt": ODOM.replace("odometry 1", "odometry 2").encode()}))
expect("odometry_unknown_version", "odometry_unknown_version/odometry.txt:1: strata.odometry version 2 is not supported")
write_log("path_escape", listed=[("odometry", "../valid/odometry.txt"), ("scans", "scans.bin"), ("groundtruth", "groundtruth.tum")])
expect("path_escape", "path_escape/manifest.json", "'../valid/odometry.txt'")
write_log("absolute_path", listed=[("odometry", "/etc/hostname"), ("scans", "scans.bin"), ("groundtruth", "groundtruth.tum")])
expect("absolute_path", "absolute_path/manifest.json", "'/etc/hostname'", "absolute")
write_log("missing_scans", base_files(**{"scans.bin": None}))
expect("missing_scans", "missing_scans/manifest.json: the scans file 'scans.bin' is missing")
write_log("changed_scans", base_files())
data = bytearray(open("changed_scans/scans.bin", "rb").read()); data[-1] ^= 1
open("changed_scans/scans.bin", "wb").write(bytes(data))
expect("changed_scans", "changed_scans/scans.bin", "SHA-256")
m = copy.deepcopy(MANIFEST); m["calibration"]["laser"]["beam_count"] = 10**6
write_log("absurd_beam_count", manifest=m); expect("absurd_beam_count", "absurd_beam_count/manifest.json", "beam_count")
