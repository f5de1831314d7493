#!/usr/bin/python3
"""bag_bench's 10x recordings, made by repeating one with writers independent of ours: a ROS 1 bag
with python3-rosbag (each pass shifted by the recording's span + 1 s: record times and every
header stamp in the messages, TF transforms' included, so the 10x bag imports; same chunk
compression) and a rosbag2 folder with Python's sqlite3 (the messages table repeated with shifted
timestamps; the CDR blobs as they are, so its header stamps repeat). The 10x MCAP is made by
tests/bag/repeat_mcap.mjs (@mcap/core).
Usage: bag_bench_10x.py ros1 IN.bag OUT.bag COMPRESSION | rosbag2 IN_FOLDER OUT_FOLDER"""
import os
import shutil
import sqlite3
import sys

REPEATS = 10

if sys.argv[1] == 'ros1':
    import genpy
    import rosbag
    _, _, src, dst, compression = sys.argv
    with rosbag.Bag(src) as bag:
        start, end = bag.get_start_time(), bag.get_end_time()
        span = genpy.Duration.from_sec(end - start + 1.0)
        def shift(msg, by):
            """Adds `by` to every genpy.Time field named stamp inside msg."""
            for name in getattr(msg, "__slots__", ()):
                v = getattr(msg, name)
                if name == "stamp" and isinstance(v, genpy.Time):
                    setattr(msg, name, v + by)
                elif isinstance(v, list):
                    for item in v:
                        shift(item, by)
                else:
                    shift(v, by)

        with rosbag.Bag(dst, 'w', compression=compression) as out:
            for k in range(REPEATS):
                for topic, msg, t in bag.read_messages():
                    if k:
                        shift(msg, span * k)
                    out.write(topic, msg, t + span * k)
else:
    _, _, src, dst = sys.argv
    shutil.rmtree(dst, ignore_errors=True)
    shutil.copytree(src, dst)
    os.chmod(dst, 0o755)
    for f in os.listdir(dst):
        os.chmod(os.path.join(dst, f), 0o644)
    db_name = [f for f in os.listdir(dst) if f.endswith('.db3')][0]
    db = sqlite3.connect(os.path.join(dst, db_name))
    lo, hi, n = db.execute('SELECT MIN(timestamp), MAX(timestamp), MAX(id) FROM messages').fetchone()
    span = hi - lo + 1000000000
    for k in range(1, REPEATS):
        db.execute('INSERT INTO messages (topic_id, timestamp, data) '
                   'SELECT topic_id, timestamp + ?, data FROM messages WHERE id <= ?', (k * span, n))
    db.commit()
    db.close()
