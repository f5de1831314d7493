#!/usr/bin/python3
"""Writes an RGB-D recording as a ROS 1 bag with Debian's python3-rosbag, an independent writer of
the bag fixtures:

    write_rgbd_ros1.py FOLDER OUT.bag raw|compressed|twin16|twin32

FOLDER is a TUM-layout folder (associations.txt, intrinsics.txt, groundtruth.txt) or a strata log
folder (strata_log.py reads it: laser, odometry, RGB-D, ground truth). Modes:
  raw          sensor_msgs/Image rgb8 (the colour images decoded by PIL) and 16UC1 depth (the
               depth PNGs decoded by PIL, in the folder's units)
  compressed   sensor_msgs/CompressedImage with the folder's JPEG/PNG bytes as they are
  twin16       as raw, the depth in millimetres with three pixels of each frame set to 1, 12345
               and 65535 mm (the extremes of 16-bit depth)
  twin32       the twin of twin16 with 32FC1 depth in metres (float32 of mm / 1000), and every
               pixel without depth written as one of NaN, +inf, -inf, 0, -1 m or 70 m in turn
               (none of them a depth 16-bit millimetres can hold)
All with sensor_msgs/CameraInfo, lz4 chunks. TUM: /tf world -> camera (the ground truth). Strata
log: /scan LaserScan, /odom nav_msgs/Odometry (odom -> base_link), /tf_static base_link -> laser
and base_link -> camera, /tf map -> base_link (the ground truth)."""
import math
import os
import sys

import genpy
import numpy
import rosbag
from PIL import Image as PilImage
from geometry_msgs.msg import TransformStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import CameraInfo, CompressedImage, Image, LaserScan
from tf2_msgs.msg import TFMessage

import strata_log

FRAME = "camera_rgb_optical_frame"
# The edited pixels of twin16/twin32 (row, column) and their millimetres.
EXTREMES = (((0, 0), 1), ((0, 1), 12345), ((0, 2), 65535))
NO_DEPTH = (float("nan"), float("inf"), float("-inf"), 0.0, -1.0, 70.0)


def lines(folder, name):
    with open(os.path.join(folder, name)) as f:
        return [l.split() for l in f if l.strip() and not l.startswith("#")]


def stamp(text):
    sec, _, frac = text.partition(".")
    return genpy.Time(int(sec), int((frac + "000000000")[:9]))


def ros_time(seconds):
    sec, nsec = strata_log.sec_nsec(seconds)
    return genpy.Time(sec, nsec)


def transform(t, parent, child, xyz, xyzw):
    m = TransformStamped()
    m.header.stamp = t
    m.header.frame_id = parent
    m.child_frame_id = child
    m.transform.translation.x, m.transform.translation.y, m.transform.translation.z = xyz
    r = m.transform.rotation
    r.x, r.y, r.z, r.w = xyzw
    return m


def depth_image(depth_path, mode):
    d = numpy.asarray(PilImage.open(depth_path)).astype("<u2")
    if mode in ("twin16", "twin32"):
        d = d.copy()
        for (row, col), mm in EXTREMES:
            d[row, col] = mm
    if mode != "twin32":
        return Image(height=d.shape[0], width=d.shape[1], encoding="16UC1", step=d.shape[1] * 2,
                     data=d.tobytes())
    metres = (d.astype("<f4") / numpy.float32(1000)).astype("<f4")
    holes = numpy.flatnonzero(d == 0)
    flat = metres.reshape(-1)
    for k, i in enumerate(holes):
        flat[i] = NO_DEPTH[k % len(NO_DEPTH)]
    return Image(height=d.shape[0], width=d.shape[1], encoding="32FC1", step=d.shape[1] * 4,
                 data=metres.tobytes())


def images(folder, rgb_path, depth_path, mode):
    """The colour and depth messages of one frame and their topics."""
    if mode == "compressed":
        kind = "png" if rgb_path.endswith(".png") else "jpeg"
        with open(os.path.join(folder, rgb_path), "rb") as f:
            color = CompressedImage(format="rgb8; %s compressed bgr8" % kind, data=f.read())
        with open(os.path.join(folder, depth_path), "rb") as f:
            depth = CompressedImage(format="16UC1; png compressed", data=f.read())
        return color, depth, ("/camera/rgb/image_color/compressed", "/camera/depth/image/compressed")
    rgb = numpy.asarray(PilImage.open(os.path.join(folder, rgb_path)).convert("RGB"))
    color = Image(height=rgb.shape[0], width=rgb.shape[1], encoding="rgb8", step=rgb.shape[1] * 3,
                  data=rgb.tobytes())
    depth = depth_image(os.path.join(folder, depth_path), mode)
    return color, depth, ("/camera/rgb/image_color", "/camera/depth/image")


def camera_info(t, width, height, fx, fy, cx, cy):
    info = CameraInfo(height=int(height), width=int(width), distortion_model="plumb_bob")
    info.header.stamp = t
    info.header.frame_id = FRAME
    info.D = [0.0] * 5
    info.K = [fx, 0, cx, 0, fy, cy, 0, 0, 1]
    return info


def frame_messages(folder, t_rgb, t_depth, rgb_path, depth_path, mode, intrinsics):
    color, depth, topics = images(folder, rgb_path, depth_path, mode)
    for msg, t in ((color, t_rgb), (depth, t_depth)):
        msg.header.stamp = t
        msg.header.frame_id = FRAME
    return [(topics[0], color, t_rgb), (topics[1], depth, t_depth),
            ("/camera/rgb/camera_info", camera_info(t_rgb, *intrinsics), t_rgb)]


def tum(folder, bag, mode):
    width, height, fx, fy, cx, cy = (float(v) for v in lines(folder, "intrinsics.txt")[0][:6])
    for rgb_stamp, rgb_path, depth_stamp, depth_path in lines(folder, "associations.txt"):
        tr, td = stamp(rgb_stamp), stamp(depth_stamp)
        for topic, msg, t in frame_messages(folder, tr, td, rgb_path, depth_path, mode,
                                            (width, height, fx, fy, cx, cy)):
            bag.write(topic, msg, t)
    for s, x, y, z, qx, qy, qz, qw in lines(folder, "groundtruth.txt"):
        t = stamp(s)
        tf = transform(t, "world", FRAME, (float(x), float(y), float(z)),
                       (float(qx), float(qy), float(qz), float(qw)))
        bag.write("/tf", TFMessage(transforms=[tf]), t)


def strata(folder, bag, mode):
    log = strata_log.read(folder)
    events = []  # (stamp in seconds, order, topic, message)
    laser, cam = log.laser, log.camera
    t0 = ros_time(log.first_stamp)
    statics = [transform(t0, "base_link", "laser", (laser["x"], laser["y"], laser["z"]),
                         (0.0, 0.0, math.sin(laser["yaw"] / 2), math.cos(laser["yaw"] / 2))),
               transform(t0, "base_link", FRAME, cam["base_from_camera"]["translation"],
                         cam["base_from_camera"]["rotation_xyzw"])]
    events.append((log.first_stamp, 0, "/tf_static", TFMessage(transforms=statics)))
    for s, ranges in log.scans:
        m = LaserScan()
        m.header.stamp = ros_time(s)
        m.header.frame_id = "laser"
        m.angle_min = laser["angle_min_rad"]
        m.angle_increment = laser["angle_increment_rad"]
        m.angle_max = laser["angle_min_rad"] + (len(ranges) - 1) * laser["angle_increment_rad"]
        m.range_min, m.range_max = laser["range_min_m"], laser["range_max_m"]
        m.ranges = ranges
        events.append((s, 1, "/scan", m))
    for s, x, y, yaw in log.odometry:
        m = Odometry()
        m.header.stamp = ros_time(s)
        m.header.frame_id = "odom"
        m.child_frame_id = "base_link"
        m.pose.pose.position.x, m.pose.pose.position.y = x, y
        m.pose.pose.orientation.z, m.pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
        events.append((s, 2, "/odom", m))
    for s, xyz, xyzw in log.truth:
        events.append((s, 3, "/tf", TFMessage(transforms=[
            transform(ros_time(s), "map", "base_link", xyz, xyzw)])))
    intrinsics = (cam["width"], cam["height"], cam["fx"], cam["fy"], cam["cx"], cam["cy"])
    for k, (s, rgb_path, depth_path) in enumerate(log.frames):
        t = ros_time(s)
        for j, (topic, msg, _) in enumerate(
                frame_messages(folder, t, t, rgb_path, depth_path, mode, intrinsics)):
            events.append((s, 4 + j, topic, msg))
    # In stamp order, as a recorder writes them.
    for s, _, topic, msg in sorted(events, key=lambda e: (e[0], e[1])):
        bag.write(topic, msg, ros_time(s))


def main(folder, out, mode):
    with rosbag.Bag(out, "w", compression="lz4") as bag:
        if strata_log.is_strata_log(folder):
            strata(folder, bag, mode)
        else:
            tum(folder, bag, mode)


if __name__ == "__main__":
    main(*sys.argv[1:4])
