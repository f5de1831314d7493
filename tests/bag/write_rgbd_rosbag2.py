#!/usr/bin/python3
"""Writes the CDR messages write_rgbd_mcap.mjs dumped (one JSON line per message) into a rosbag2
folder with Python's sqlite3: metadata.yaml and one .db3 of the old schema (tables topics and
messages, no message definitions), as rosbag2's sqlite3 storage writes them.

    write_rgbd_rosbag2.py DUMP.jsonl OUT_FOLDER"""
import base64
import json
import os
import sqlite3
import sys


def main(dump, out):
    os.makedirs(out, exist_ok=True)
    db = os.path.join(out, os.path.basename(out.rstrip("/")) + "_0.db3")
    if os.path.exists(db):
        os.remove(db)
    con = sqlite3.connect(db)
    con.execute("CREATE TABLE topics(id INTEGER PRIMARY KEY,name TEXT NOT NULL,type TEXT NOT NULL,"
                "serialization_format TEXT NOT NULL,offered_qos_profiles TEXT NOT NULL)")
    con.execute("CREATE TABLE messages(id INTEGER PRIMARY KEY,topic_id INTEGER NOT NULL,"
                "timestamp INTEGER NOT NULL, data BLOB NOT NULL)")
    con.execute("CREATE INDEX timestamp_idx ON messages (timestamp ASC)")
    topics, counts, times = {}, {}, []
    with open(dump) as f:
        for line in f:
            m = json.loads(line)
            if m["topic"] not in topics:
                topics[m["topic"]] = (len(topics) + 1, m["type"])
                con.execute("INSERT INTO topics VALUES (?, ?, ?, 'cdr', '')",
                            (len(topics), m["topic"], m["type"]))
            counts[m["topic"]] = counts.get(m["topic"], 0) + 1
            times.append(int(m["time_ns"]))
            con.execute("INSERT INTO messages (topic_id, timestamp, data) VALUES (?, ?, ?)",
                        (topics[m["topic"]][0], int(m["time_ns"]), base64.b64decode(m["cdr"])))
    con.commit()
    con.close()
    meta = ["rosbag2_bagfile_information:", "  version: 4", "  storage_identifier: sqlite3",
            "  relative_file_paths:", "    - " + os.path.basename(db),
            "  duration:", "    nanoseconds: %d" % (max(times) - min(times)),
            "  starting_time:", "    nanoseconds_since_epoch: %d" % min(times),
            "  message_count: %d" % len(times), "  topics_with_message_count:"]
    for topic, (_, type_) in topics.items():
        meta += ["    - topic_metadata:", "        name: " + topic, "        type: " + type_,
                 "        serialization_format: cdr", '        offered_qos_profiles: ""',
                 "      message_count: %d" % counts[topic]]
    meta += ['  compression_format: ""', '  compression_mode: ""']
    with open(os.path.join(out, "metadata.yaml"), "w") as f:
        f.write("\n".join(meta) + "\n")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
