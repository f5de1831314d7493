// Writes an MCAP file N times over (bench/bag_bench's 10x recording) with @mcap/core, an
// independent reader and writer: every message of pass k is decoded with its schema
// (@foxglove/rosmsg2-serialization), every header stamp in it (any {sec, nanosec} field named
// `stamp`, TF transforms' included) and its log and publish times shifted by k x (the
// recording's span + 1 s), and encoded again, so the result is a longer recording that imports,
// not the same messages N times. Chunks of the input's largest uncompressed chunk size, compressed
// with zstd (@foxglove/wasm-zstd) or as LZ4 frames (lz4js).
//
//   node repeat_mcap.mjs IN.mcap OUT.mcap zstd|lz4 REPEATS
import { openSync, readSync, fstatSync, writeSync, closeSync } from "node:fs";
import { McapIndexedReader, McapWriter } from "@mcap/core";
import { parse } from "@foxglove/rosmsg";
import { MessageReader, MessageWriter } from "@foxglove/rosmsg2-serialization";
import { shift } from "./shift_stamps.mjs";
import * as zstd from "@foxglove/wasm-zstd";
import lz4 from "lz4js";

const [inPath, outPath, compression, repeatsText] = process.argv.slice(2);
const repeats = Number(repeatsText);
await zstd.isLoaded;

const inFd = openSync(inPath, "r");
const readable = {
  size: async () => BigInt(fstatSync(inFd).size),
  read: async (offset, length) => {
    const buffer = new Uint8Array(Number(length));
    readSync(inFd, buffer, 0, Number(length), Number(offset));
    return buffer;
  },
};
const reader = await McapIndexedReader.Initialize({
  readable,
  decompressHandlers: {
    zstd: (buffer, size) => zstd.decompress(buffer, Number(size)),
    lz4: (buffer, size) => lz4.decompress(buffer, Number(size)),
  },
});

const outFd = openSync(outPath, "w");
let position = 0n;
const writer = new McapWriter({
  writable: {
    position: () => position,
    write: async (buffer) => {
      writeSync(outFd, buffer);
      position += BigInt(buffer.byteLength);
    },
  },
  useChunks: true,
  chunkSize: Math.max(...reader.chunkIndexes.map((c) => Number(c.uncompressedSize))),
  compressChunk: (data) =>
    compression === "zstd"
      ? { compression: "zstd", compressedData: zstd.compress(data, 3) }
      : { compression: "lz4", compressedData: lz4.compress(data) },
});
await writer.start({ profile: reader.header.profile, library: "strata tests/bag/repeat_mcap.mjs" });

const schemaIds = new Map();
for (const [id, s] of reader.schemasById) {
  if (s.encoding !== "ros2msg") throw new Error(`${inPath}: schema ${s.name} is ${s.encoding}, not ros2msg`);
  schemaIds.set(id, await writer.registerSchema({ name: s.name, encoding: s.encoding, data: s.data }));
}
const channels = new Map();
for (const [id, c] of reader.channelsById) {
  const text = new TextDecoder().decode(reader.schemasById.get(c.schemaId).data);
  const definitions = parse(text, { ros2: true });
  channels.set(id, {
    id: await writer.registerChannel({ topic: c.topic, schemaId: schemaIds.get(c.schemaId),
                                       messageEncoding: c.messageEncoding, metadata: c.metadata }),
    read: new MessageReader(definitions),
    write: new MessageWriter(definitions),
  });
}

const start = reader.chunkIndexes.reduce((m, c) => (c.messageStartTime < m ? c.messageStartTime : m), 2n ** 64n);
const end = reader.chunkIndexes.reduce((m, c) => (c.messageEndTime > m ? c.messageEndTime : m), 0n);
const span = end - start + 1000000000n;

let sequence = 0;
for (let k = 0; k < repeats; ++k) {
  const ns = BigInt(k) * span;
  for await (const m of reader.readMessages()) {
    const c = channels.get(m.channelId);
    const data = k === 0 ? m.data : c.write.writeMessage(shift(c.read.readMessage(m.data), ns));
    await writer.addMessage({ channelId: c.id, sequence: sequence++, logTime: m.logTime + ns,
                              publishTime: m.publishTime + ns, data });
  }
}
await writer.end();
closeSync(outFd);
closeSync(inFd);
