#!/usr/bin/python3
"""Writes small bags with message-level faults, with Debian's python3-rosbag (ROS 1) and Python's
sqlite3 (rosbag2, old schema), for the importer's bad-input tests:

    write_bad_bags.py OUT_DIR

  zero_scans.db3      rosbag2: a /scan LaserScan topic with no message (and an /odom with some)
  bad_step.bag        ROS 1: an Image whose step x height disagrees with its data
  bad_step_32fc1.bag  ROS 1: a 32FC1 depth Image whose step is 2 bytes a pixel
  bad_size_32fc1.bag  ROS 1: a 32FC1 depth Image whose data is short of step x height
  md5_mismatch.bag    ROS 1: a LaserScan definition whose md5sum is not the connection's
  disagreeing.bag     ROS 1: a LaserScan definition (with its own, consistent md5sum) that is not
                      the standard one (angle_min as float64)
  two_scans.bag       ROS 1: two LaserScan topics (ambiguous)
  jumping_stamps.bag  ROS 1: LaserScan header stamps 1 2 3 100 4 5 5.5 5.2 (one far jump and back,
                      one message out of order)
"""
import hashlib
import io
import sqlite3
import struct
import sys

import genpy
import rosbag
from nav_msgs.msg import Odometry
from sensor_msgs.msg import CameraInfo, Image, LaserScan


def scan(sec):
    m = LaserScan()
    m.header.stamp = genpy.Time(sec, 0)
    m.header.frame_id = "laser"
    m.angle_min, m.angle_max, m.angle_increment = -1.0, 1.0, 1.0
    m.range_min, m.range_max = 0.1, 10.0
    m.ranges = [1.0, 2.0, 3.0]
    return m


def serialise(msg):
    buf = io.BytesIO()
    msg.serialize(buf)
    return buf.getvalue()


def main(out):
    # rosbag2 old schema, written as rosbag2's sqlite3 storage does (tables topics, messages).
    con = sqlite3.connect(f"{out}/zero_scans.db3")
    con.execute("CREATE TABLE topics(id INTEGER PRIMARY KEY,name TEXT NOT NULL,type TEXT NOT NULL,"
                "serialization_format TEXT NOT NULL,offered_qos_profiles TEXT NOT NULL)")
    con.execute("CREATE TABLE messages(id INTEGER PRIMARY KEY,topic_id INTEGER NOT NULL,"
                "timestamp INTEGER NOT NULL, data BLOB NOT NULL)")
    con.execute("INSERT INTO topics VALUES (1, '/scan', 'sensor_msgs/msg/LaserScan', 'cdr', '')")
    con.execute("INSERT INTO topics VALUES (2, '/odom', 'nav_msgs/msg/Odometry', 'cdr', '')")
    for i in range(3):
        # nav_msgs/msg/Odometry in CDR: header (sec, nanosec, "odom"), "base_link", then doubles.
        body = struct.pack("<iI", 100 + i, 0) + struct.pack("<I", 5) + b"odom\0"
        body += b"\0" * ((-len(body)) % 4) + struct.pack("<I", 10) + b"base_link\0"
        body += b"\0" * ((-len(body)) % 8)
        body += struct.pack("<7d", 0.1 * i, 0, 0, 0, 0, 0, 1) + struct.pack("<36d", *[0] * 36)
        body += struct.pack("<6d", *[0] * 6) + struct.pack("<36d", *[0] * 36)
        con.execute("INSERT INTO messages VALUES (?, 2, ?, ?)",
                    (i + 1, (100 + i) * 10**9, b"\x00\x01\x00\x00" + body))
    con.commit()
    con.close()

    with rosbag.Bag(f"{out}/bad_step.bag", "w") as b:
        for sec, (enc, step, data) in enumerate([("rgb8", 10, bytes(18)), ("16UC1", 6, bytes(12))]):
            img = Image()
            img.header.stamp = genpy.Time(10, 0)
            img.header.frame_id = "camera"
            img.height, img.width, img.encoding, img.step, img.data = 2, 3, enc, step, data
            b.write("/camera/rgb" if enc == "rgb8" else "/camera/depth", img, genpy.Time(10, sec))
        info = CameraInfo()
        info.header.stamp = genpy.Time(10, 0)
        info.header.frame_id = "camera"
        info.height, info.width, info.distortion_model = 2, 3, "plumb_bob"
        info.D = [0.0] * 5
        info.K = [2, 0, 1.5, 0, 2, 1, 0, 0, 1]
        b.write("/camera/camera_info", info, genpy.Time(10, 0))

    for name, step, data in (("bad_step_32fc1", 6, bytes(12)), ("bad_size_32fc1", 12, bytes(20))):
        with rosbag.Bag(f"{out}/{name}.bag", "w") as b:
            img = Image()
            img.header.stamp = genpy.Time(10, 0)
            img.header.frame_id = "camera"
            img.height, img.width, img.encoding, img.step, img.data = 2, 3, "32FC1", step, data
            b.write("/camera/depth", img, genpy.Time(10, 0))

    changed = LaserScan._full_text.replace("float32 angle_min", "float64 angle_min", 1)
    with rosbag.Bag(f"{out}/md5_mismatch.bag", "w") as b:
        header = {"topic": "/scan", "type": "sensor_msgs/LaserScan", "md5sum": LaserScan._md5sum,
                  "message_definition": changed}
        b.write("/scan", scan(1), genpy.Time(1, 0), connection_header=header)

    # md5 of the changed definition, computed as genmsg does, so only the layout disagrees.
    header_md5 = "2176decaecbce78abc3b96ef049fabed"
    text = "\n".join([header_md5 + " header", "float64 angle_min", "float32 angle_max",
                      "float32 angle_increment", "float32 time_increment", "float32 scan_time",
                      "float32 range_min", "float32 range_max", "float32[] ranges",
                      "float32[] intensities"])
    md5 = hashlib.md5(text.encode()).hexdigest()
    with rosbag.Bag(f"{out}/disagreeing.bag", "w") as b:
        data = serialise(scan(1))
        data = data[:data.index(b"laser") + 5] + struct.pack("<d", -1.0) + data[data.index(b"laser") + 9:]
        header = {"topic": "/scan", "type": "sensor_msgs/LaserScan", "md5sum": md5,
                  "message_definition": changed}
        b.write("/scan", ("sensor_msgs/LaserScan", data, md5, None), genpy.Time(1, 0), raw=True,
                connection_header=header)

    with rosbag.Bag(f"{out}/two_scans.bag", "w") as b:
        for i in range(3):
            b.write("/front/scan", scan(i + 1), genpy.Time(i + 1, 0))
            b.write("/rear/scan", scan(i + 1), genpy.Time(i + 1, 1))


def jumping(out):
    with rosbag.Bag(f"{out}/jumping_stamps.bag", "w") as b:
        for i, sec in enumerate([1, 2, 3, 100, 4, 5, 5.5, 5.2]):
            m = scan(0)
            m.header.stamp = genpy.Time.from_sec(sec)
            b.write("/scan", m, genpy.Time(i + 1, 0))


if __name__ == "__main__":
    jumping(sys.argv[1])
    main(sys.argv[1])
