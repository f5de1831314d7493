rosbag2_bagfile_information:
  version: 5
  storage_identifier: sqlite3
  relative_file_paths:
  - split_0.db3
  - split_1.db3
  duration:
    nanoseconds: 800000000
  starting_time:
    nanoseconds_since_epoch: 1700000000000000000
  message_count: 9
  topics_with_message_count:
  - topic_metadata:
      name: /chatter
      type: std_msgs/msg/String
      serialization_format: cdr
      offered_qos_profiles: ''
    message_count: 6
  - topic_metadata:
      name: /status
      type: std_msgs/msg/String
      serialization_format: cdr
      offered_qos_profiles: ''
    message_count: 3
  compression_format: ''
  compression_mode: ''
