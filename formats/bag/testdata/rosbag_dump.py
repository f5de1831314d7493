#!/usr/bin/python3
"""Prints every message of ROS 1 bags as Debian's python3-rosbag (the reference reader) reads it:
one line per message, `FILE<TAB>topic<TAB>type<TAB>record time ns<TAB>sha256 of the serialised
bytes`, for formats/bag's test to compare with our reader."""
import hashlib
import sys

import rosbag

for path in sys.argv[1:]:
    with rosbag.Bag(path) as bag:
        for topic, (datatype, data, _md5, _pos, _pytype), t in bag.read_messages(raw=True):
            print(f'{path}\t{topic}\t{datatype}\t{t.to_nsec()}\t{hashlib.sha256(data).hexdigest()}')
