// Writes an RGB-D recording as an MCAP file of the ros2 profile with @mcap/core, its messages
// serialised to CDR by @foxglove/rosmsg2-serialization: an independent writer of the bag fixtures.
//
//   node write_rgbd_mcap.mjs FOLDER OUT.mcap zstd|lz4 [CDR_DUMP.jsonl]
//
// FOLDER is a TUM-layout folder (associations.txt, intrinsics.txt, groundtruth.txt) or a strata
// log folder (strata_log.mjs reads it). Topics: /camera/rgb/image_color/compressed
// (CompressedImage, the folder's JPEG/PNG bytes as they are), /camera/depth/image/compressed
// (CompressedImage "16UC1; png compressed", the folder's depth PNG bytes: depth in the folder's
// units), /camera/rgb/camera_info (CameraInfo); TUM: /tf (TFMessage world -> camera: the ground
// truth); strata log: /scan (LaserScan), /odom (Odometry odom -> base_link), /tf_static
// (base_link -> laser and -> camera), /tf (map -> base_link: the ground truth), in stamp order.
// Chunks of 256 KiB compressed with zstd (@foxglove/wasm-zstd) or LZ4 frames (lz4js). CDR_DUMP
// receives one JSON line per message (topic, type, log time in ns, CDR bytes in base64) for the
// rosbag2 writer (write_rgbd_rosbag2.py).
import { readFileSync, writeFileSync, openSync, writeSync, closeSync } from "node:fs";
import { join } from "node:path";
import { McapWriter } from "@mcap/core";
import { parse } from "@foxglove/rosmsg";
import { MessageWriter } from "@foxglove/rosmsg2-serialization";
import * as zstd from "@foxglove/wasm-zstd";
import lz4 from "lz4js";
import { definition } from "./ros2_definitions.mjs";
import { isStrataLog, readStrataLog, secNsec } from "./strata_log.mjs";

const [folder, outPath, compression, dumpPath] = process.argv.slice(2);
const lines = (f) =>
  readFileSync(join(folder, f), "utf8").split("\n").map((l) => l.trim()).filter((l) => l && !l.startsWith("#"));

// Stamps: the folder's decimal seconds as integer sec + nanosec, exactly as written.
function stamp(text) {
  const [s, f = ""] = text.split(".");
  return { sec: Number(s), nanosec: Number((f + "000000000").slice(0, 9)) };
}
const ns = (t) => BigInt(t.sec) * 1000000000n + BigInt(t.nanosec);

await zstd.isLoaded;
const fd = openSync(outPath, "w");
let position = 0n;
const writable = {
  position: () => position,
  write: async (buffer) => {
    writeSync(fd, buffer);
    position += BigInt(buffer.byteLength);
  },
};
const writer = new McapWriter({
  writable,
  useChunks: true,
  chunkSize: 256 * 1024,
  compressChunk: (data) =>
    compression === "zstd"
      ? { compression: "zstd", compressedData: zstd.compress(data, 3) }
      : { compression: "lz4", compressedData: lz4.compress(data) },
});
await writer.start({ profile: "ros2", library: "strata tests/bag/write_rgbd_mcap.mjs" });

const channels = {};
const writers = {};
async function channel(topic, type) {
  const text = definition(type);
  const schemaId = await writer.registerSchema({
    name: type, encoding: "ros2msg", data: new TextEncoder().encode(text) });
  channels[topic] = await writer.registerChannel({
    topic, schemaId, messageEncoding: "cdr", metadata: new Map() });
  writers[topic] = [type, new MessageWriter(parse(text, { ros2: true }))];
}
await channel("/camera/rgb/image_color/compressed", "sensor_msgs/msg/CompressedImage");
await channel("/camera/depth/image/compressed", "sensor_msgs/msg/CompressedImage");
await channel("/camera/rgb/camera_info", "sensor_msgs/msg/CameraInfo");
await channel("/tf", "tf2_msgs/msg/TFMessage");
const strata = isStrataLog(folder);
if (strata) {
  await channel("/tf_static", "tf2_msgs/msg/TFMessage");
  await channel("/scan", "sensor_msgs/msg/LaserScan");
  await channel("/odom", "nav_msgs/msg/Odometry");
}

const dump = [];
let sequence = 0;
async function add(topic, t, message) {
  const [type, w] = writers[topic];
  const data = w.writeMessage(message);
  await writer.addMessage({ channelId: channels[topic], sequence: sequence++, logTime: ns(t),
                            publishTime: ns(t), data });
  dump.push(JSON.stringify({ topic, type, time_ns: ns(t).toString(),
                             cdr: Buffer.from(data).toString("base64") }));
}

const frame_id = "camera_rgb_optical_frame";
const header = (t, frame = frame_id) => ({ stamp: t, frame_id: frame });
// One RGB-D frame's colour, depth and camera info messages.
function frameMessages(tr, td, rgbPath, depthPath, [width, height, fx, fy, cx, cy]) {
  const colorBytes = readFileSync(join(folder, rgbPath));
  return [
    ["/camera/rgb/image_color/compressed", tr, {
      header: header(tr), format: rgbPath.endsWith(".png") ? "rgb8; png compressed bgr8" : "rgb8; jpeg compressed bgr8",
      data: new Uint8Array(colorBytes) }],
    ["/camera/depth/image/compressed", td, {
      header: header(td), format: "16UC1; png compressed", data: new Uint8Array(readFileSync(join(folder, depthPath))) }],
    ["/camera/rgb/camera_info", tr, {
      header: header(tr), height, width, distortion_model: "plumb_bob", d: [0, 0, 0, 0, 0],
      k: [fx, 0, cx, 0, fy, cy, 0, 0, 1], r: [1, 0, 0, 0, 1, 0, 0, 0, 1],
      p: [fx, 0, cx, 0, 0, fy, cy, 0, 0, 0, 1, 0], binning_x: 0, binning_y: 0,
      roi: { x_offset: 0, y_offset: 0, height: 0, width: 0, do_rectify: false } }],
  ];
}
const transform = (t, parent, child, [x, y, z], [qx, qy, qz, qw]) => ({
  header: header(t, parent), child_frame_id: child,
  transform: { translation: { x, y, z }, rotation: { x: qx, y: qy, z: qz, w: qw } } });

if (!strata) {
  const frames = lines("associations.txt").map((l) => l.split(/\s+/));
  const intrinsics = lines("intrinsics.txt")[0].split(/\s+/).map(Number);
  for (const [rgbStamp, rgbPath, depthStamp, depthPath] of frames) {
    for (const [topic, t, msg] of frameMessages(stamp(rgbStamp), stamp(depthStamp), rgbPath, depthPath, intrinsics)) {
      await add(topic, t, msg);
    }
  }
  // The ground truth as the TF of a motion-capture system: world -> camera at its own stamps.
  for (const l of lines("groundtruth.txt")) {
    const [s, x, y, z, qx, qy, qz, qw] = l.split(/\s+/);
    const t = stamp(s);
    await add("/tf", t, { transforms: [transform(t, "world", frame_id, [x, y, z].map(Number), [qx, qy, qz, qw].map(Number))] });
  }
} else {
  const log = readStrataLog(folder);
  const { laser, camera: cam } = log;
  const events = [];  // [stamp in seconds, order, topic, message]
  const t0 = secNsec(log.firstStamp);
  events.push([log.firstStamp, 0, "/tf_static", { transforms: [
    transform(t0, "base_link", "laser", [laser.x, laser.y, laser.z], [0, 0, Math.sin(laser.yaw / 2), Math.cos(laser.yaw / 2)]),
    transform(t0, "base_link", frame_id, cam.base_from_camera.translation, cam.base_from_camera.rotation_xyzw)] }]);
  for (const [s, ranges] of log.scans) {
    events.push([s, 1, "/scan", {
      header: header(secNsec(s), "laser"), angle_min: laser.angle_min_rad,
      angle_max: laser.angle_min_rad + (ranges.length - 1) * laser.angle_increment_rad,
      angle_increment: laser.angle_increment_rad, time_increment: 0, scan_time: 0,
      range_min: laser.range_min_m, range_max: laser.range_max_m, ranges, intensities: new Float32Array(0) }]);
  }
  const zeros = new Array(36).fill(0);
  for (const [s, x, y, yaw] of log.odometry) {
    events.push([s, 2, "/odom", {
      header: header(secNsec(s), "odom"), child_frame_id: "base_link",
      pose: { pose: { position: { x, y, z: 0 }, orientation: { x: 0, y: 0, z: Math.sin(yaw / 2), w: Math.cos(yaw / 2) } }, covariance: zeros },
      twist: { twist: { linear: { x: 0, y: 0, z: 0 }, angular: { x: 0, y: 0, z: 0 } }, covariance: zeros } }]);
  }
  for (const [s, xyz, xyzw] of log.truth) {
    events.push([s, 3, "/tf", { transforms: [transform(secNsec(s), "map", "base_link", xyz, xyzw)] }]);
  }
  const intrinsics = [cam.width, cam.height, cam.fx, cam.fy, cam.cx, cam.cy];
  for (const [s, rgbPath, depthPath] of log.frames) {
    const t = secNsec(s);
    frameMessages(t, t, rgbPath, depthPath, intrinsics).forEach(([topic, , msg], j) => events.push([s, 4 + j, topic, msg]));
  }
  // In stamp order, as a recorder writes them.
  events.sort((a, b) => a[0] - b[0] || a[1] - b[1]);
  for (const [s, , topic, msg] of events) await add(topic, secNsec(s), msg);
}
await writer.end();
closeSync(fd);
if (dumpPath) writeFileSync(dumpPath, dump.join("\n") + "\n");
