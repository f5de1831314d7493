#!/usr/bin/python3
"""Writes the small rosbag2 bags of formats/bag's tests with Python's sqlite3 and the zstd command
line tool (writers independent of our C++): the table layouts of rosbag2's sqlite3 storage, schema
v4 (with message_definitions) and the older schema (topics + messages only), split files, per-message
and per-file zstd. The data blobs are CDR std_msgs/String messages (encapsulation 00 01 00 00,
u32 length counting the NUL)."""
import os
import shutil
import sqlite3
import struct
import subprocess
import sys

import yaml

STRING_DEFINITION = 'string data\n'


def cdr_string(text):
    raw = text.encode() + b'\0'
    return b'\x00\x01\x00\x00' + struct.pack('<I', len(raw)) + raw


def zstd(data):
    return subprocess.run(['zstd', '-q', '-c', '-19'], input=data, stdout=subprocess.PIPE, check=True).stdout


def write_db(path, rows, v4, compress_messages=False):
    if os.path.exists(path):
        os.remove(path)
    db = sqlite3.connect(path)
    if v4:
        db.executescript('''
CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
CREATE TABLE metadata(id INTEGER PRIMARY KEY, metadata_version INTEGER NOT NULL, metadata TEXT NOT NULL);
CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,
  serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL, type_description_hash TEXT NOT NULL);
CREATE TABLE message_definitions(id INTEGER PRIMARY KEY, topic_type TEXT NOT NULL, encoding TEXT NOT NULL,
  encoded_message_definition TEXT NOT NULL, type_description_hash TEXT NOT NULL);
CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, timestamp INTEGER NOT NULL, data BLOB NOT NULL);
CREATE INDEX timestamp_idx ON messages (timestamp ASC);
INSERT INTO schema VALUES (4, 'humble');
''')
        db.execute("INSERT INTO message_definitions VALUES (1, 'std_msgs/msg/String', 'ros2msg', ?, '')",
                   (STRING_DEFINITION,))
        topic_sql = "INSERT INTO topics VALUES (?, ?, 'std_msgs/msg/String', 'cdr', '', '')"
    else:
        db.executescript('''
CREATE TABLE topics(id INTEGER PRIMARY KEY,name TEXT NOT NULL,type TEXT NOT NULL,serialization_format TEXT NOT NULL,offered_qos_profiles TEXT NOT NULL);
CREATE TABLE messages(id INTEGER PRIMARY KEY,topic_id INTEGER NOT NULL,timestamp INTEGER NOT NULL, data BLOB NOT NULL);
CREATE INDEX timestamp_idx ON messages (timestamp ASC);
''')
        topic_sql = "INSERT INTO topics VALUES (?, ?, 'std_msgs/msg/String', 'cdr', '')"
    # Topic ids differ between split files on purpose: the reader maps them by name and type.
    topics = sorted({topic for topic, _, _ in rows}, reverse=v4)
    for i, topic in enumerate(topics):
        db.execute(topic_sql, (i + 1, topic))
    for topic, stamp, text in rows:
        data = cdr_string(text)
        if compress_messages:
            data = zstd(data)
        db.execute('INSERT INTO messages (topic_id, timestamp, data) VALUES (?, ?, ?)',
                   (topics.index(topic) + 1, stamp, data))
    db.commit()
    db.close()


def rows(first, count):
    return [('/chatter' if i % 3 else '/status', 1700000000000000000 + i * 100000000, f'message {i}')
            for i in range(first, first + count)]


def metadata(folder, files, all_rows, compression_format='', compression_mode='', storage='sqlite3'):
    counts = {}
    for topic, _, _ in all_rows:
        counts[topic] = counts.get(topic, 0) + 1
    info = {'rosbag2_bagfile_information': {
        'version': 5, 'storage_identifier': storage, 'relative_file_paths': files,
        'duration': {'nanoseconds': all_rows[-1][1] - all_rows[0][1]},
        'starting_time': {'nanoseconds_since_epoch': all_rows[0][1]},
        'message_count': len(all_rows),
        'topics_with_message_count': [
            {'topic_metadata': {'name': t, 'type': 'std_msgs/msg/String', 'serialization_format': 'cdr',
                                'offered_qos_profiles': ''}, 'message_count': n} for t, n in sorted(counts.items())],
        'compression_format': compression_format, 'compression_mode': compression_mode}}
    with open(os.path.join(folder, 'metadata.yaml'), 'w') as f:
        yaml.safe_dump(info, f, sort_keys=False)


def folder(path):
    shutil.rmtree(path, ignore_errors=True)
    os.makedirs(path)
    return path


if __name__ == '__main__':
    out = sys.argv[1] if len(sys.argv) > 1 else '.'
    # Schema v4, two split files, read in the order metadata.yaml lists them.
    d = folder(f'{out}/rosbag2_split')
    first, second = rows(0, 5), rows(5, 4)
    write_db(f'{d}/split_0.db3', first, v4=True)
    write_db(f'{d}/split_1.db3', second, v4=True)
    metadata(d, ['split_0.db3', 'split_1.db3'], first + second)
    # The older schema, one file.
    write_db(f'{out}/rosbag2_old_schema.db3', rows(0, 6), v4=False)
    # Per-message zstd.
    d = folder(f'{out}/rosbag2_zstd_message')
    write_db(f'{d}/bag_0.db3', rows(0, 6), v4=True, compress_messages=True)
    metadata(d, ['bag_0.db3'], rows(0, 6), 'zstd', 'MESSAGE')
    # Per-file zstd.
    d = folder(f'{out}/rosbag2_zstd_file')
    write_db(f'{d}/bag_0.db3', rows(0, 6), v4=True)
    subprocess.run(['zstd', '-q', '--rm', '-19', f'{d}/bag_0.db3', '-o', f'{d}/bag_0.db3.zstd'], check=True)
    metadata(d, ['bag_0.db3.zstd'], rows(0, 6), 'zstd', 'FILE')
    # The mcap storage: metadata.yaml beside two MCAP split files written by make_mcap.mjs.
    os.makedirs(f'{out}/rosbag2_mcap', exist_ok=True)
    metadata(f'{out}/rosbag2_mcap', ['bag_0.mcap', 'bag_1.mcap'], rows(0, 12), storage='mcap')
