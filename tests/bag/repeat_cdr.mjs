// bench/bag_bench's 10x rosbag2 recording, the CDR part (@foxglove/rosmsg2-serialization, an
// independent reader and writer): reads one JSON line per message of a rosbag2 database
// ({topic, type, time_ns, cdr: base64}, as bag_bench_10x.py dumps them) and writes them REPEATS
// times over; in pass k every header stamp (any {sec, nanosec} field named `stamp`, TF
// transforms' included) and the message's time are shifted by k x SPAN_NS, so the result is a
// longer recording, not the same stamps again. Types without a definition in
// ros2_definitions.mjs (std_msgs/String, geometry_msgs/Twist: no stamps) are repeated as they are.
//
//   node repeat_cdr.mjs IN.jsonl OUT.jsonl REPEATS SPAN_NS
import { readFileSync, openSync, writeSync, closeSync } from "node:fs";
import { parse } from "@foxglove/rosmsg";
import { MessageReader, MessageWriter } from "@foxglove/rosmsg2-serialization";
import { shift } from "./shift_stamps.mjs";
import { definition, types } from "./ros2_definitions.mjs";

const [inPath, outPath, repeatsText, spanText] = process.argv.slice(2);
const repeats = Number(repeatsText);
const span = BigInt(spanText);
const messages = readFileSync(inPath, "utf8").split("\n").filter((l) => l).map((l) => JSON.parse(l));

const codecs = new Map();
for (const type of types) {
  const definitions = parse(definition(type), { ros2: true });
  codecs.set(type, { read: new MessageReader(definitions), write: new MessageWriter(definitions) });
}

const out = openSync(outPath, "w");
for (let k = 0; k < repeats; ++k) {
  const ns = BigInt(k) * span;
  for (const m of messages) {
    const c = codecs.get(m.type);
    let cdr = m.cdr;
    if (k > 0 && c) {
      const bytes = c.write.writeMessage(shift(c.read.readMessage(Buffer.from(m.cdr, "base64")), ns));
      cdr = Buffer.from(bytes.buffer, bytes.byteOffset, bytes.byteLength).toString("base64");
    }
    writeSync(out, JSON.stringify({ topic: m.topic, type: m.type,
                                    time_ns: (BigInt(m.time_ns) + ns).toString(), cdr }) + "\n");
  }
}
closeSync(out);
