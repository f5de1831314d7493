"""Reads a strata log folder (formats/log/README.md) for the bag fixture writers, in Python's own
terms (json, struct, hashlib), independently of formats/log: the laser and camera calibration,
the scans, the odometry, the RGB-D index and the ground truth. As a program it writes a copy of
a log as a ROS recording carries it:

    strata_log.py ros IN_LOG OUT_LOG

every stamp rounded to whole nanoseconds (ROS header stamps are integer seconds and
nanoseconds), the laser's angle_min, angle_increment, range_min and range_max rounded to
float32 (sensor_msgs/LaserScan's types) and each ground-truth quaternion written as the
9-decimal one that normalising leaves unchanged (a TF carries a unit quaternion, which its
readers normalise: a 9-decimal quaternion is a few 1e-10 off unit length, and normalised it can
round to another last digit); nothing else changes (ranges are float32 already)."""
import decimal
import hashlib
import json
import math
import os
import shutil
import struct
import sys


def is_strata_log(folder):
    path = os.path.join(folder, "manifest.json")
    if not os.path.exists(path):
        return False
    with open(path) as f:
        return json.load(f).get("format") == "strata.log"


def sec_nsec(seconds):
    """A stamp in seconds (a double) as ROS's integer seconds and nanoseconds: the exact value of
    the double rounded to the nearest nanosecond (as JavaScript's toFixed(9) does)."""
    ns = (decimal.Decimal(seconds) * 10**9).to_integral_value(rounding=decimal.ROUND_HALF_UP)
    return int(ns) // 10**9, int(ns) % 10**9


def ns_seconds(seconds):
    """The double nearest to the stamp rounded to whole nanoseconds."""
    sec, nsec = sec_nsec(seconds)
    return float(decimal.Decimal(sec) + decimal.Decimal(nsec) / 10**9)


def _rows(path):
    with open(path) as f:
        return [l.split() for l in f if l.strip() and not l.startswith("#")]


class Log:
    pass


def read(folder):
    with open(os.path.join(folder, "manifest.json")) as f:
        m = json.load(f)
    log = Log()
    calibration = m["calibration"]
    laser = calibration["laser"]
    log.laser = dict(laser, **laser["base_from_laser"], z=laser["mount_height_m"])
    log.camera = calibration["camera"]
    files = {e["role"]: os.path.join(folder, e["path"]) for e in m["files"]}
    # scans.bin: the 32-byte binary header (its size at offset 16), then u32 beam count, u64 scan
    # count and per scan an f64 stamp and the f32 ranges.
    with open(files["scans"], "rb") as f:
        data = f.read()
    at = struct.unpack_from("<I", data, 16)[0]
    beams, count = struct.unpack_from("<IQ", data, at)
    at += 12
    log.scans = []
    for _ in range(count):
        log.scans.append((struct.unpack_from("<d", data, at)[0],
                          list(struct.unpack_from("<%df" % beams, data, at + 8))))
        at += 8 + 4 * beams
    log.odometry = [tuple(float(v) for v in r[:4]) for r in _rows(files["odometry"])]
    log.frames = [(float(r[0]), r[1], r[2]) for r in _rows(files["rgbd_index"])]
    log.truth = [(float(r[0]), tuple(float(v) for v in r[1:4]), tuple(float(v) for v in r[4:8]))
                 for r in _rows(files["groundtruth"])]
    log.first_stamp = min(s[0] for s in log.odometry + log.scans)
    return log


def _float32(v):
    return struct.unpack("<f", struct.pack("<f", v))[0]


def _restamp_text(path):
    """Rewrites the first column (the stamp) of every data line of a text stream."""
    out = []
    with open(path) as f:
        for line in f:
            if line.strip() and not line.startswith("#"):
                stamp, rest = line.split(None, 1)
                line = "%.9f %s" % (ns_seconds(float(stamp)), rest)
            out.append(line)
    with open(path, "w") as f:
        f.write("".join(out))


def _unit_quaternion_text(path):
    """Rewrites the quaternion (the last four columns) of every data line of a TUM file to the
    fixed point of normalising and rounding to 9 decimals."""
    out = []
    with open(path) as f:
        for line in f:
            if line.strip() and not line.startswith("#"):
                v = line.split()
                q = [float(x) for x in v[4:8]]
                for _ in range(10):
                    n = math.sqrt(sum(x * x for x in q))
                    r = [float("%.9f" % (x / n)) for x in q]
                    if r == q:
                        break
                    q = r
                line = " ".join(v[:4] + ["%.9f" % x for x in q]) + "\n"
            out.append(line)
    with open(path, "w") as f:
        f.write("".join(out))


def write_as_ros_carries(src, dst):
    shutil.rmtree(dst, ignore_errors=True)
    shutil.copytree(src, dst)
    path = os.path.join(dst, "manifest.json")
    with open(path) as f:
        m = json.load(f)
    laser = m["calibration"]["laser"]
    for k in ("angle_min_rad", "angle_increment_rad", "range_min_m", "range_max_m"):
        laser[k] = _float32(laser[k])
    for e in m["files"]:
        f = os.path.join(dst, e["path"])
        if e["role"] == "scans":
            data = bytearray(open(f, "rb").read())
            at = struct.unpack_from("<I", data, 16)[0]
            beams, count = struct.unpack_from("<IQ", data, at)
            at += 12
            for _ in range(count):
                struct.pack_into("<d", data, at, ns_seconds(struct.unpack_from("<d", data, at)[0]))
                at += 8 + 4 * beams
            open(f, "wb").write(bytes(data))
        elif e["role"] in ("odometry", "rgbd_index", "groundtruth"):
            _restamp_text(f)
            if e["role"] == "groundtruth":
                _unit_quaternion_text(f)
        e["sha256"] = hashlib.sha256(open(f, "rb").read()).hexdigest()
    with open(path, "w") as f:
        json.dump(m, f, indent=2)
        f.write("\n")


if __name__ == "__main__" and sys.argv[1] == "ros":
    write_as_ros_carries(sys.argv[2], sys.argv[3])
