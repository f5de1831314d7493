// Writes the small MCAP files of formats/bag's tests with npm @mcap/core (an independent writer):
// chunks compressed by the lz4 and zstd command-line tools, an unchunked file (messages at the top
// level) and a ros1 profile file. Run: NODE_PATH=<folder with node_modules> node make_mcap.mjs OUT
// (tests/bag's package.json holds @mcap/core).
import { execFileSync } from "node:child_process";
import { mkdirSync, writeFileSync } from "node:fs";
import { createRequire } from "node:module";

const require = createRequire(process.env.NODE_PATH + "/");
const { McapWriter } = require("@mcap/core");

class Buffered {
  chunks = [];
  size = 0n;
  position() { return this.size; }
  async write(data) { this.chunks.push(Buffer.from(data)); this.size += BigInt(data.byteLength); }
  bytes() { return Buffer.concat(this.chunks); }
}

const tool = (name) => (data) => ({
  compression: name,
  compressedData: execFileSync(name, ["-q", "-c"], { input: Buffer.from(data) }),
});

// CDR std_msgs/String: encapsulation 00 01 00 00, u32 length counting the NUL, bytes, NUL.
function cdrString(text) {
  const raw = Buffer.from(text + "\0");
  const out = Buffer.alloc(8 + raw.length);
  out.writeUInt32LE(0x00000100, 0);
  out.writeUInt32LE(raw.length, 4);
  raw.copy(out, 8);
  return out;
}
// ROS 1 std_msgs/String: u32 length (no NUL), bytes.
function ros1String(text) {
  const raw = Buffer.from(text);
  const out = Buffer.alloc(4 + raw.length);
  out.writeUInt32LE(raw.length, 0);
  raw.copy(out, 4);
  return out;
}

async function write(path, { profile = "ros2", compress, useChunks = true, first = 0, count = 12 }) {
  const w = new Buffered();
  const writer = new McapWriter({ writable: w, useChunks, chunkSize: 256, compressChunk: compress });
  await writer.start({ profile, library: "@mcap/core" });
  const ros2 = profile === "ros2";
  const schema = await writer.registerSchema({
    name: ros2 ? "std_msgs/msg/String" : "std_msgs/String",
    encoding: ros2 ? "ros2msg" : "ros1msg",
    data: new TextEncoder().encode("string data\n"),
  });
  const metadata = ros2 ? new Map() : new Map([["md5sum", "992ce8a1687cec8c8bd883ec73ca41d1"]]);
  const chatter = await writer.registerChannel({ topic: "/chatter", schemaId: schema, messageEncoding: ros2 ? "cdr" : "ros1", metadata });
  const status = await writer.registerChannel({ topic: "/status", schemaId: schema, messageEncoding: ros2 ? "cdr" : "ros1", metadata });
  for (let i = first; i < first + count; ++i) {
    const t = 1700000000000000000n + BigInt(i) * 100000000n;
    await writer.addMessage({
      channelId: i % 3 ? chatter : status, sequence: i, logTime: t, publishTime: t,
      data: (ros2 ? cdrString : ros1String)(`message ${i}`),
    });
  }
  await writer.end();
  writeFileSync(path, w.bytes());
}

const out = process.argv[2] ?? ".";
await write(`${out}/mcap_zstd.mcap`, { compress: tool("zstd") });
await write(`${out}/mcap_lz4.mcap`, { compress: tool("lz4") });
await write(`${out}/mcap_none.mcap`, {});
await write(`${out}/mcap_unchunked.mcap`, { useChunks: false });
await write(`${out}/mcap_ros1.mcap`, { profile: "ros1", compress: tool("zstd") });
// A rosbag2 folder of the mcap storage: two split files (metadata.yaml by make_rosbag2.py).
mkdirSync(`${out}/rosbag2_mcap`, { recursive: true });
await write(`${out}/rosbag2_mcap/bag_0.mcap`, { compress: tool("zstd"), first: 0, count: 7 });
await write(`${out}/rosbag2_mcap/bag_1.mcap`, { compress: tool("zstd"), first: 7, count: 5 });
