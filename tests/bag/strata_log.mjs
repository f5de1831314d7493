// Reads a strata log folder (formats/log/README.md) for the MCAP fixture writer, in Node's own
// terms, independently of formats/log (as strata_log.py does for the Python writers): the laser
// and camera calibration, the scans, the odometry, the RGB-D index and the ground truth.
import { existsSync, readFileSync } from "node:fs";
import { join } from "node:path";

export function isStrataLog(folder) {
  const path = join(folder, "manifest.json");
  return existsSync(path) && JSON.parse(readFileSync(path, "utf8")).format === "strata.log";
}

// A stamp in seconds (a double) as ROS's integer seconds and nanoseconds: the exact value of the
// double rounded to the nearest nanosecond (toFixed rounds the exact binary value, as
// strata_log.py's decimal arithmetic does).
export function secNsec(seconds) {
  const [s, f] = seconds.toFixed(9).split(".");
  return { sec: Number(s), nanosec: Number(f) };
}

const rows = (path) =>
  readFileSync(path, "utf8").split("\n").map((l) => l.trim())
    .filter((l) => l && !l.startsWith("#")).map((l) => l.split(/\s+/));

export function readStrataLog(folder) {
  const m = JSON.parse(readFileSync(join(folder, "manifest.json"), "utf8"));
  const files = Object.fromEntries(m.files.map((e) => [e.role, join(folder, e.path)]));
  const laser = m.calibration.laser;
  // scans.bin: the 32-byte binary header (its size at offset 16), then u32 beam count, u64 scan
  // count and per scan an f64 stamp and the f32 ranges.
  const b = readFileSync(files.scans);
  const view = new DataView(b.buffer, b.byteOffset, b.byteLength);
  let at = view.getUint32(16, true);
  const beams = view.getUint32(at, true);
  const count = Number(view.getBigUint64(at + 4, true));
  at += 12;
  const scans = [];
  for (let i = 0; i < count; ++i) {
    const ranges = new Float32Array(beams);
    for (let k = 0; k < beams; ++k) ranges[k] = view.getFloat32(at + 8 + 4 * k, true);
    scans.push([view.getFloat64(at, true), ranges]);
    at += 8 + 4 * beams;
  }
  const odometry = rows(files.odometry).map((r) => r.slice(0, 4).map(Number));
  return {
    laser: { ...laser, ...laser.base_from_laser, z: laser.mount_height_m },
    camera: m.calibration.camera,
    scans,
    odometry,
    frames: rows(files.rgbd_index).map((r) => [Number(r[0]), r[1], r[2]]),
    truth: rows(files.groundtruth).map((r) => [Number(r[0]), r.slice(1, 4).map(Number), r.slice(4, 8).map(Number)]),
    firstStamp: Math.min(...odometry.map((o) => o[0]), ...scans.map((s) => s[0])),
  };
}
