#!/usr/bin/python3
"""Writes the small ROS 1 bags of formats/bag's tests with Debian's python3-rosbag (an independent
writer): chunks none / bz2 / lz4, a small chunk threshold so that there are several chunks, and /tf
on two connections of two types (tf2_msgs/TFMessage and the older tf/tfMessage, same layout).
rosbag's writer keeps one connection per topic; swapping its topic -> connection entry per type is
the only way to make it write a second connection on /tf (as two publishers recorded together do)."""
import sys

import genpy
import rosbag
from geometry_msgs.msg import TransformStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import LaserScan
from tf2_msgs.msg import TFMessage


class OldTfMessage(TFMessage):
    """tf/tfMessage: the same fields and md5sum as tf2_msgs/TFMessage under its old name."""
    _type = 'tf/tfMessage'


def write(path, compression):
    with rosbag.Bag(path, 'w', compression=compression, chunk_threshold=1500) as bag:
        tf_connections = {}
        for i in range(6):
            t = genpy.Time(1700000000 + i // 2, (i % 2) * 500000000)
            scan = LaserScan()
            scan.header.seq = i
            scan.header.stamp = t
            scan.header.frame_id = 'laser'
            scan.angle_min, scan.angle_max = -1.5, 1.5
            scan.angle_increment = 0.1
            scan.range_min, scan.range_max = 0.1, 20.0
            scan.ranges = [1.0 + 0.01 * k + i for k in range(31)]
            bag.write('/scan', scan, t)
            odom = Odometry()
            odom.header.seq = i
            odom.header.stamp = t
            odom.header.frame_id = 'odom'
            odom.child_frame_id = 'base_link'
            odom.pose.pose.position.x = 0.1 * i
            odom.pose.pose.orientation.w = 1.0
            bag.write('/odom', odom, t)
            tf = (TFMessage if i % 2 == 0 else OldTfMessage)()
            ts = TransformStamped()
            ts.header.stamp = t
            ts.header.frame_id = 'odom'
            ts.child_frame_id = 'base_link'
            ts.transform.translation.x = 0.1 * i
            ts.transform.rotation.w = 1.0
            tf.transforms = [ts]
            bag._topic_connections.pop('/tf', None)
            if tf._type in tf_connections:
                bag._topic_connections['/tf'] = tf_connections[tf._type]
            bag.write('/tf', tf, t)
            tf_connections[tf._type] = bag._topic_connections['/tf']


if __name__ == '__main__':
    out = sys.argv[1] if len(sys.argv) > 1 else '.'
    for compression in ('none', 'bz2', 'lz4'):
        write(f'{out}/ros1_{compression}.bag', compression)
