#!/usr/bin/python3
"""Writes an RGB-D sequence folder (TUM layout) as a ROS 1 bag with Debian's python3-rosbag, an
independent writer of the bag fixtures:

    write_rgbd_ros1.py FOLDER OUT.bag raw|compressed

raw: sensor_msgs/Image rgb8 (the folder's colour images decoded by PIL) and 16UC1 depth (its
depth PNGs decoded by PIL, in the folder's units); compressed: sensor_msgs/CompressedImage with
the folder's JPEG/PNG bytes as they are. Both with sensor_msgs/CameraInfo and /tf world -> camera
(the ground truth), lz4 chunks."""
import os
import sys

import genpy
import numpy
import rosbag
from PIL import Image as PilImage
from geometry_msgs.msg import TransformStamped
from sensor_msgs.msg import CameraInfo, CompressedImage, Image
from tf2_msgs.msg import TFMessage

FRAME = "camera_rgb_optical_frame"


def lines(folder, name):
    with open(os.path.join(folder, name)) as f:
        return [l.split() for l in f if l.strip() and not l.startswith("#")]


def stamp(text):
    sec, _, frac = text.partition(".")
    return genpy.Time(int(sec), int((frac + "000000000")[:9]))


def main(folder, out, mode):
    width, height, fx, fy, cx, cy = (float(v) for v in lines(folder, "intrinsics.txt")[0][:6])
    with rosbag.Bag(out, "w", compression="lz4") as bag:
        for rgb_stamp, rgb_path, depth_stamp, depth_path in lines(folder, "associations.txt"):
            tr, td = stamp(rgb_stamp), stamp(depth_stamp)
            if mode == "raw":
                rgb = numpy.asarray(PilImage.open(os.path.join(folder, rgb_path)).convert("RGB"))
                color = Image(height=rgb.shape[0], width=rgb.shape[1], encoding="rgb8",
                              step=rgb.shape[1] * 3, data=rgb.tobytes())
                d = numpy.asarray(PilImage.open(os.path.join(folder, depth_path))).astype("<u2")
                depth = Image(height=d.shape[0], width=d.shape[1], encoding="16UC1",
                              step=d.shape[1] * 2, data=d.tobytes())
                topics = ("/camera/rgb/image_color", "/camera/depth/image")
            else:
                with open(os.path.join(folder, rgb_path), "rb") as f:
                    color = CompressedImage(format="rgb8; jpeg compressed bgr8", data=f.read())
                with open(os.path.join(folder, depth_path), "rb") as f:
                    depth = CompressedImage(format="16UC1; png compressed", data=f.read())
                topics = ("/camera/rgb/image_color/compressed", "/camera/depth/image/compressed")
            for msg, t in ((color, tr), (depth, td)):
                msg.header.stamp = t
                msg.header.frame_id = FRAME
            bag.write(topics[0], color, tr)
            bag.write(topics[1], depth, td)
            info = CameraInfo(height=int(height), width=int(width), distortion_model="plumb_bob")
            info.header.stamp = tr
            info.header.frame_id = FRAME
            info.D = [0.0] * 5
            info.K = [fx, 0, cx, 0, fy, cy, 0, 0, 1]
            bag.write("/camera/rgb/camera_info", info, tr)
        for s, x, y, z, qx, qy, qz, qw in lines(folder, "groundtruth.txt"):
            t = TransformStamped()
            t.header.stamp = stamp(s)
            t.header.frame_id = "world"
            t.child_frame_id = FRAME
            t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = (
                float(x), float(y), float(z))
            r = t.transform.rotation
            r.x, r.y, r.z, r.w = float(qx), float(qy), float(qz), float(qw)
            bag.write("/tf", TFMessage(transforms=[t]), stamp(s))


if __name__ == "__main__":
    main(*sys.argv[1:4])
