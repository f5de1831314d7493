#!/usr/bin/python3
"""bag_bench's 10x recordings, made by repeating one with writers independent of ours: a ROS 1 bag
with python3-rosbag (each pass shifted by the recording's span + 1 s: record times and every
header stamp in the messages, TF transforms' included, so the 10x bag imports; same chunk
compression) and a rosbag2 folder with Python's sqlite3 (the source's tables and metadata.yaml,
the messages repeated with their timestamps shifted the same way and their CDR header stamps
shifted by @foxglove/rosmsg2-serialization in tests/bag/repeat_cdr.mjs). The 10x MCAP is made by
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
    import base64
    import json
    import re
    import subprocess
    import tempfile
    _, _, src, dst = sys.argv
    shutil.rmtree(dst, ignore_errors=True)
    os.makedirs(dst)
    db_name = [f for f in sorted(os.listdir(src)) if f.endswith('.db3')][0]
    source = sqlite3.connect('file:' + os.path.join(src, db_name) + '?mode=ro', uri=True)
    lo, hi = source.execute('SELECT MIN(timestamp), MAX(timestamp) FROM messages').fetchone()
    span = hi - lo + 1000000000
    types = dict(source.execute('SELECT id, type FROM topics'))
    names = dict(source.execute('SELECT id, name FROM topics'))
    with tempfile.TemporaryDirectory() as tmp:
        dump, shifted = os.path.join(tmp, 'in.jsonl'), os.path.join(tmp, 'out.jsonl')
        with open(dump, 'w') as f:
            for topic_id, t, data in source.execute(
                    'SELECT topic_id, timestamp, data FROM messages ORDER BY id'):
                f.write(json.dumps({'topic': names[topic_id], 'type': types[topic_id],
                                    'time_ns': str(t),
                                    'cdr': base64.b64encode(data).decode()}) + '\n')
        # The CDR stamps are shifted by @foxglove/rosmsg2-serialization (tests/bag/repeat_cdr.mjs).
        repeat = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'tests', 'bag',
                              'repeat_cdr.mjs')
        subprocess.run(['node', repeat, dump, shifted, str(REPEATS), str(span)], check=True)
        out = sqlite3.connect(os.path.join(dst, db_name))
        for (sql,) in source.execute(
                "SELECT sql FROM sqlite_master WHERE sql IS NOT NULL ORDER BY rowid"):
            out.execute(sql)
        out.executemany('INSERT INTO topics VALUES (?, ?, ?, ?, ?)',
                        source.execute('SELECT * FROM topics'))
        ids = {name: i for i, name in names.items()}
        with open(shifted) as f:
            out.executemany('INSERT INTO messages (topic_id, timestamp, data) VALUES (?, ?, ?)',
                            ((ids[m['topic']], int(m['time_ns']), base64.b64decode(m['cdr']))
                             for m in map(json.loads, f)))
        out.commit()
        out.close()
    source.close()
    with open(os.path.join(src, 'metadata.yaml')) as f:
        meta = f.read()
    meta = re.sub(r'(message_count: )(\d+)', lambda m: m.group(1) + str(int(m.group(2)) * REPEATS),
                  meta)
    meta = re.sub(r'(duration:\n\s+nanoseconds: )(\d+)',
                  lambda m: m.group(1) + str(hi + (REPEATS - 1) * span - lo), meta)
    with open(os.path.join(dst, 'metadata.yaml'), 'w') as f:
        f.write(meta)
