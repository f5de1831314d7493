rosbag2_bagfile_information:
  version: 5
  storage_identifier: mcap
  relative_file_paths:
  - bag_0.mcap
  - bag_1.mcap
  duration:
    nanoseconds: 1100000000
  starting_time:
    nanoseconds_since_epoch: 1700000000000000000
  message_count: 12
  topics_with_message_count:
  - topic_metadata:
      name: /chatter
      type: std_msgs/msg/String
      serialization_format: cdr
      offered_qos_profiles: ''
    message_count: 8
  - topic_metadata:
      name: /status
      type: std_msgs/msg/String
      serialization_format: cdr
      offered_qos_profiles: ''
    message_count: 4
  compression_format: ''
  compression_mode: ''
