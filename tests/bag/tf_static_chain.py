#!/usr/bin/python3
"""Independent reference for the importer's extrinsics: reads the /tf_static messages of a
rosbag2 .db3 with Python's sqlite3, decodes their CDR (tf2_msgs/msg/TFMessage) field by field
with struct, and prints PARENT_from_CHILD along the chain of static links as
"x y z qx qy qz qw" (quaternion composition in Python, no shared code with the importer).

    tf_static_chain.py BAG.db3 PARENT CHILD"""
import sqlite3
import struct
import sys


def decode_tf(data):
    assert data[0] == 0 and data[1] == 1, "little-endian CDR expected"
    pos = 4

    def align(n):
        nonlocal pos
        pos += (-(pos - 4)) % n

    def u32():
        nonlocal pos
        align(4)
        (v,) = struct.unpack_from("<I", data, pos)
        pos += 4
        return v

    def string():
        nonlocal pos
        n = u32()
        s = data[pos:pos + n - 1].decode()
        pos += n
        return s

    def f64():
        nonlocal pos
        align(8)
        (v,) = struct.unpack_from("<d", data, pos)
        pos += 8
        return v

    out = []
    for _ in range(u32()):
        u32()  # sec (int32; same alignment)
        u32()  # nanosec
        parent = string()
        child = string()
        t = [f64() for _ in range(3)]
        q = [f64() for _ in range(4)]
        out.append((parent, child, t, q))
    return out


def qmul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return [aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz]


def rotate(q, v):
    x, y, z, w = qmul(qmul(q, [v[0], v[1], v[2], 0.0]), [-q[0], -q[1], -q[2], q[3]])
    return [x, y, z]


def main(db, parent, child):
    con = sqlite3.connect(db)
    (topic_id,) = con.execute("select id from topics where name = '/tf_static'").fetchone()
    links = {}
    for (data,) in con.execute("select data from messages where topic_id = ?", (topic_id,)):
        for p, c, t, q in decode_tf(bytes(data)):
            links[c] = (p, t, q)
    # Walk up from the child to the parent: parent_from_child = ... * link(c1) * link(child).
    t, q, frame = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], child
    while frame != parent:
        p, lt, lq = links[frame]
        t = [a + b for a, b in zip(rotate(lq, t), lt)]
        q = qmul(lq, q)
        frame = p
    print(" ".join("%.17g" % v for v in t + q))


if __name__ == "__main__":
    main(*sys.argv[1:4])
