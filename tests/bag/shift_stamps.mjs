// A decoded ROS 2 message (@foxglove/rosmsg2-serialization's objects) with every header stamp
// (any {sec, nanosec} field named `stamp`, TF transforms' included) moved by `ns` nanoseconds:
// repeat_mcap.mjs and repeat_cdr.mjs make the 10x recordings of bench/bag_bench with it.
export function shift(value, ns) {
  if (Array.isArray(value)) return value.map((v) => shift(v, ns));
  if (value === null || typeof value !== "object" || ArrayBuffer.isView(value)) return value;
  const out = {};
  for (const [k, v] of Object.entries(value)) {
    if (k === "stamp" && v && typeof v.sec === "number" && typeof v.nanosec === "number") {
      const t = BigInt(v.sec) * 1000000000n + BigInt(v.nanosec) + ns;
      out[k] = { sec: Number(t / 1000000000n), nanosec: Number(t % 1000000000n) };
    } else {
      out[k] = shift(v, ns);
    }
  }
  return out;
}
