// Writes CDR messages of the standard types with @foxglove/rosmsg2-serialization (and one
// big-endian Odometry with @foxglove/cdr), an independent ROS 2 serialiser, for
// formats/rosmsg's tests: `node write_cdr.mjs OUT_DIR` writes <name>.cdr and <name>.msg (the
// definition) per message.
import { writeFileSync } from "node:fs";
import { parse } from "@foxglove/rosmsg";
import { MessageWriter } from "@foxglove/rosmsg2-serialization";
import { CdrWriter, EncapsulationKind } from "@foxglove/cdr";
import { definition } from "./ros2_definitions.mjs";

const out = process.argv[2];
const header = (sec, nanosec, frame_id) => ({ stamp: { sec, nanosec }, frame_id });
const cov = Array.from({ length: 36 }, (_, i) => i * 0.5);
const messages = {
  laserscan: ["sensor_msgs/msg/LaserScan", {
    header: header(1663967375, 548411329, "rplidar_link"), angle_min: -3.1415927, angle_max: 3.1415927,
    angle_increment: 0.0087266, time_increment: 0.0001, scan_time: 0.1, range_min: 0.15, range_max: 12,
    ranges: new Float32Array([1.5, Infinity, 2.25, 0.0]), intensities: new Float32Array([47, 0, 47, 0]) }],
  odometry: ["nav_msgs/msg/Odometry", {
    header: header(1663967376, 1000, "odom"), child_frame_id: "base_link",
    pose: { pose: { position: { x: 1.25, y: -0.5, z: 0 }, orientation: { x: 0, y: 0, z: Math.sin(0.3), w: Math.cos(0.3) } }, covariance: cov },
    twist: { twist: { linear: { x: 0.2, y: 0, z: 0 }, angular: { x: 0, y: 0, z: 0.1 } }, covariance: cov } }],
  image: ["sensor_msgs/msg/Image", {
    header: header(10, 5, "camera"), height: 2, width: 3, encoding: "rgb8", is_bigendian: 0, step: 9,
    data: new Uint8Array([1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18]) }],
  compressedimage: ["sensor_msgs/msg/CompressedImage", {
    header: header(11, 7, "camera"), format: "jpeg", data: new Uint8Array([0xff, 0xd8, 0xff, 0xd9]) }],
  camerainfo: ["sensor_msgs/msg/CameraInfo", {
    header: header(12, 9, "camera"), height: 480, width: 640, distortion_model: "plumb_bob",
    d: [0.1, -0.2, 0.001, 0.002, 0.05], k: [535.4, 0, 320.1, 0, 539.2, 247.6, 0, 0, 1],
    r: [1, 0, 0, 0, 1, 0, 0, 0, 1], p: [535.4, 0, 320.1, 0, 0, 539.2, 247.6, 0, 0, 0, 1, 0],
    binning_x: 0, binning_y: 0, roi: { x_offset: 0, y_offset: 0, height: 0, width: 0, do_rectify: false } }],
  tf: ["tf2_msgs/msg/TFMessage", { transforms: [
    { header: header(13, 11, "odom"), child_frame_id: "base_link",
      transform: { translation: { x: 1, y: 2, z: 0 }, rotation: { x: 0, y: 0, z: Math.sin(0.25), w: Math.cos(0.25) } } },
    { header: header(13, 12, "base_link"), child_frame_id: "rplidar_link",
      transform: { translation: { x: -0.04, y: 0, z: 0.193 }, rotation: { x: 0, y: 0, z: 1, w: 0 } } }] }],
};
for (const [name, [type, msg]] of Object.entries(messages)) {
  const def = definition(type);
  const writer = new MessageWriter(parse(def, { ros2: true }));
  writeFileSync(`${out}/${name}.cdr`, writer.writeMessage(msg));
  writeFileSync(`${out}/${name}.msg`, def);
}
// The Odometry above, big endian, field by field.
const w = new CdrWriter({ kind: EncapsulationKind.CDR_BE });
const o = messages.odometry[1];
w.int32(o.header.stamp.sec); w.uint32(o.header.stamp.nanosec); w.string(o.header.frame_id);
w.string(o.child_frame_id);
const p = o.pose.pose;
for (const v of [p.position.x, p.position.y, p.position.z, p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w]) w.float64(v);
for (const v of cov) w.float64(v);
const t = o.twist.twist;
for (const v of [t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z]) w.float64(v);
for (const v of cov) w.float64(v);
writeFileSync(`${out}/odometry_be.cdr`, w.data);
