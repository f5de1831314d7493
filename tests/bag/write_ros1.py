#!/usr/bin/python3
"""Writes ROS 1 serialised messages of the standard types with Debian's genpy message classes
(python3-sensor-msgs, python3-nav-msgs, python3-tf2-msgs), an independent ROS 1 serialiser, for
formats/rosmsg's tests: `write_ros1.py OUT_DIR` writes <name>.ros1, <name>.msg (the full
definition text, as a bag's connection record carries it) and <name>.md5 per message."""
import io
import math
import struct
import sys

import genpy
from geometry_msgs.msg import TransformStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import CameraInfo, CompressedImage, Image, LaserScan
from tf2_msgs.msg import TFMessage


def header(msg, sec, nsec, frame):
    msg.header.seq = 7
    msg.header.stamp = genpy.Time(sec, nsec)
    msg.header.frame_id = frame


def main(out):
    scan = LaserScan()
    header(scan, 1271193000, 250000000, "/laser")
    scan.angle_min, scan.angle_max, scan.angle_increment = -2.0862, 2.0923, 0.0061
    scan.time_increment, scan.scan_time, scan.range_min, scan.range_max = 1e-4, 0.1, 0.02, 5.6
    scan.ranges = [1.5, float("inf"), 2.25, 0.0]
    scan.intensities = []

    odom = Odometry()
    header(odom, 1300000000, 123456789, "odom")
    odom.child_frame_id = "base_link"
    odom.pose.pose.position.x, odom.pose.pose.position.y = 1.25, -0.5
    odom.pose.pose.orientation.z, odom.pose.pose.orientation.w = math.sin(0.3), math.cos(0.3)
    odom.pose.covariance = [i * 0.5 for i in range(36)]

    image = Image()
    header(image, 10, 5, "camera")
    image.height, image.width, image.encoding, image.step = 2, 3, "rgb8", 9
    image.data = bytes(range(1, 19))

    depth = Image()
    header(depth, 10, 6, "camera")
    depth.height, depth.width, depth.encoding, depth.step = 1, 2, "16UC1", 4
    depth.data = bytes([0x10, 0x27, 0xff, 0x00])  # 10000, 255

    # 32FC1 metres, little and big endian: 1.5 m, NaN, +inf, 0, -1 m, 70 m (beyond 16-bit
    # millimetres), 1 mm and 65.535 m (the extremes 16-bit millimetres hold).
    metres = (1.5, float("nan"), float("inf"), 0.0, -1.0, 70.0, 0.001, 65.535)
    depth32, depth32be = Image(), Image()
    for msg, order, big in ((depth32, "<", 0), (depth32be, ">", 1)):
        header(msg, 10, 8, "camera")
        msg.height, msg.width, msg.encoding, msg.is_bigendian, msg.step = 2, 4, "32FC1", big, 16
        msg.data = struct.pack(order + "8f", *metres)

    compressed = CompressedImage()
    header(compressed, 11, 7, "camera")
    compressed.format = "jpeg"
    compressed.data = bytes([0xFF, 0xD8, 0xFF, 0xD9])

    info = CameraInfo()
    header(info, 12, 9, "camera")
    info.height, info.width, info.distortion_model = 480, 640, "plumb_bob"
    info.D = [0.1, -0.2, 0.001, 0.002, 0.05]
    info.K = [535.4, 0, 320.1, 0, 539.2, 247.6, 0, 0, 1]

    tf = TFMessage()
    for frame, child, x, yaw in (("odom", "base_link", 1.0, 0.5), ("base_link", "laser", -0.04, 0.0)):
        t = TransformStamped()
        t.header.stamp = genpy.Time(13, 11)
        t.header.frame_id = frame
        t.child_frame_id = child
        t.transform.translation.x = x
        t.transform.rotation.z, t.transform.rotation.w = math.sin(yaw / 2), math.cos(yaw / 2)
        tf.transforms.append(t)

    for name, msg in (("laserscan", scan), ("odometry", odom), ("image", image), ("depth", depth),
                      ("depth32", depth32), ("depth32be", depth32be), ("compressedimage", compressed), ("camerainfo", info), ("tf", tf)):
        buf = io.BytesIO()
        msg.serialize(buf)
        open(f"{out}/{name}.ros1", "wb").write(buf.getvalue())
        open(f"{out}/{name}.msg", "w").write(msg._full_text)
        open(f"{out}/{name}.md5", "w").write(msg._md5sum)


if __name__ == "__main__":
    main(sys.argv[1])
