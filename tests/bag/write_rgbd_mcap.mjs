// Writes an RGB-D sequence folder (TUM layout: associations.txt, intrinsics.txt, groundtruth.txt)
// as an MCAP file of the ros2 profile with @mcap/core, its messages serialised to CDR by
// @foxglove/rosmsg2-serialization: an independent writer of the bag fixtures.
//
//   node write_rgbd_mcap.mjs FOLDER OUT.mcap zstd|lz4 [CDR_DUMP.jsonl]
//
// Topics: /camera/rgb/image_color/compressed (CompressedImage, the folder's JPEG/PNG bytes as they
// are), /camera/depth/image/compressed (CompressedImage "16UC1; png compressed", the folder's depth
// PNG bytes: depth in the folder's units), /camera/rgb/camera_info (CameraInfo), /tf (TFMessage
// world -> camera: the ground truth). Chunks of 256 KiB compressed with zstd (@foxglove/wasm-zstd)
// or LZ4 frames (lz4js). CDR_DUMP receives one JSON line per message (topic, type, log time in ns,
// CDR bytes in base64) for the rosbag2 writer (write_rgbd_rosbag2.py).
import { readFileSync, writeFileSync, openSync, writeSync, closeSync } from "node:fs";
import { join } from "node:path";
import { McapWriter } from "@mcap/core";
import { parse } from "@foxglove/rosmsg";
import { MessageWriter } from "@foxglove/rosmsg2-serialization";
import * as zstd from "@foxglove/wasm-zstd";
import lz4 from "lz4js";
import { definition } from "./ros2_definitions.mjs";

const [folder, outPath, compression, dumpPath] = process.argv.slice(2);
const lines = (f) =>
  readFileSync(join(folder, f), "utf8").split("\n").map((l) => l.trim()).filter((l) => l && !l.startsWith("#"));
const frames = lines("associations.txt").map((l) => l.split(/\s+/));
const [width, height, fx, fy, cx, cy] = lines("intrinsics.txt")[0].split(/\s+/).map(Number);
const truth = lines("groundtruth.txt").map((l) => l.split(/\s+/).map(Number));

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
for (const [rgbStamp, rgbPath, depthStamp, depthPath] of frames) {
  const tr = stamp(rgbStamp);
  const td = stamp(depthStamp);
  const header = (t) => ({ stamp: t, frame_id });
  const colorBytes = readFileSync(join(folder, rgbPath));
  await add("/camera/rgb/image_color/compressed", tr, {
    header: header(tr), format: rgbPath.endsWith(".png") ? "rgb8; png compressed bgr8" : "rgb8; jpeg compressed bgr8",
    data: new Uint8Array(colorBytes) });
  await add("/camera/depth/image/compressed", td, {
    header: header(td), format: "16UC1; png compressed", data: new Uint8Array(readFileSync(join(folder, depthPath))) });
  await add("/camera/rgb/camera_info", tr, {
    header: header(tr), height, width, distortion_model: "plumb_bob", d: [0, 0, 0, 0, 0],
    k: [fx, 0, cx, 0, fy, cy, 0, 0, 1], r: [1, 0, 0, 0, 1, 0, 0, 0, 1],
    p: [fx, 0, cx, 0, 0, fy, cy, 0, 0, 0, 1, 0], binning_x: 0, binning_y: 0,
    roi: { x_offset: 0, y_offset: 0, height: 0, width: 0, do_rectify: false } });
}
// The ground truth as the TF of a motion-capture system: world -> camera at its own stamps.
const gtLines = lines("groundtruth.txt");
for (const l of gtLines) {
  const [s, x, y, z, qx, qy, qz, qw] = l.split(/\s+/);
  const t = stamp(s);
  await add("/tf", t, { transforms: [{ header: { stamp: t, frame_id: "world" }, child_frame_id: frame_id,
    transform: { translation: { x: Number(x), y: Number(y), z: Number(z) },
                 rotation: { x: Number(qx), y: Number(qy), z: Number(qz), w: Number(qw) } } }] });
}
await writer.end();
closeSync(fd);
if (dumpPath) writeFileSync(dumpPath, dump.join("\n") + "\n");
