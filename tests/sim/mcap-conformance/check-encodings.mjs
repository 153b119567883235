// Reads demtrack recordings (a `demtrack sim` session and a live
// demtrackd station) as Foxglove would: every channel through @mcap/core,
// every protobuf channel decoded by protobufjs from the schema's own
// FileDescriptorSet (the MCAP protobuf profile), each foxglove.* type
// compared field by field (name, number, type, repeated) with the
// definition @foxglove/schemas publishes, and the log times checked
// against the wall clock around the recording.
// Usage: node check-encodings.mjs WALL_BEFORE_NS WALL_AFTER_NS FILE.mcap...
// Exit status 0 only if every check of every file passed.
import { readFile } from "node:fs/promises";
import { createRequire } from "node:module";
import { McapIndexedReader } from "@mcap/core";
import { loadDecompressHandlers } from "@mcap/support";
import protobuf from "protobufjs";
import descriptor from "protobufjs/ext/descriptor/index.js";

const require = createRequire(import.meta.url);
const { foxgloveMessageSchemas, foxgloveEnumSchemas } = require("@foxglove/schemas/internal/schemas.js");
const { generateProto } = require("@foxglove/schemas/internal/generateProto.js");

const failures = [];
function check(file, cond, what) {
  if (!cond) failures.push(`${file}: ${what}`);
  return cond;
}

const bufferReadable = (buf) => ({
  size: async () => BigInt(buf.byteLength),
  read: async (offset, length) => buf.subarray(Number(offset), Number(offset) + Number(length)),
});

// The published definition of foxglove.<name> as protobufjs parses it.
const published = new Map();
function publishedType(name) {
  if (!published.has(name)) {
    const schema = foxgloveMessageSchemas[name];
    if (!schema) return undefined;
    const enums = Object.values(foxgloveEnumSchemas).filter((e) => e.parentSchemaName === name);
    const root = protobuf.parse(generateProto(schema, enums), { keepCase: true }).root;
    published.set(name, root.lookupType(`foxglove.${name}`));
  }
  return published.get(name);
}

const typeName = (f) => (f.resolvedType ? f.resolvedType.fullName.replace(/^\./, "") : f.type);

// Our foxglove.<name> and every foxglove type it uses, against the published ones.
function compareFoxglove(file, ours, seen = new Set()) {
  const name = ours.fullName.replace(/^\.foxglove\./, "");
  if (seen.has(name)) return;
  seen.add(name);
  const theirs = publishedType(name);
  if (!check(file, theirs !== undefined, `foxglove.${name}: not a published Foxglove schema`)) return;
  ours.resolveAll();
  const local = (t) => t.replace(/^foxglove\./, "").replace(new RegExp(`^${name}\\.`), "");
  const a = Object.fromEntries(ours.fieldsArray.map((f) => [f.name, `${f.id}:${f.repeated ? "repeated " : ""}${local(typeName(f))}`]));
  const b = Object.fromEntries(theirs.fieldsArray.map((f) => [f.name, `${f.id}:${f.repeated ? "repeated " : ""}${local(f.type)}`]));
  check(file, JSON.stringify(a, Object.keys(a).sort()) === JSON.stringify(b, Object.keys(b).sort()),
    `foxglove.${name}: fields ${JSON.stringify(a)} differ from the published ${JSON.stringify(b)}`);
  // Nested enums: the same names for the same numbers.
  for (const f of ours.fieldsArray) {
    if (!(f.resolvedType instanceof protobuf.Enum)) continue;
    const published = theirs.nested?.[f.resolvedType.name];
    check(file, published && JSON.stringify(published.values) === JSON.stringify(f.resolvedType.values),
      `foxglove.${name}.${f.resolvedType.name}: values ${JSON.stringify(f.resolvedType.values)} differ from the published ${JSON.stringify(published?.values)}`);
  }
  for (const f of ours.fieldsArray) {
    if (f.resolvedType instanceof protobuf.Type && f.resolvedType.fullName.startsWith(".foxglove."))
      compareFoxglove(file, f.resolvedType, seen);
  }
}

const toNs = (ts) => BigInt(ts.seconds ?? 0) * 1000000000n + BigInt(ts.nanos ?? 0);

async function checkFile(file, wallBefore, wallAfter) {
  const buf = new Uint8Array(await readFile(file));
  const reader = await McapIndexedReader.Initialize({ readable: bufferReadable(buf), decompressHandlers: await loadDecompressHandlers() });
  const meta = new Map();
  for await (const m of reader.readMetadata()) meta.set(m.name, m.metadata);
  const clock = meta.get("demtrack.clock");
  if (!check(file, clock !== undefined, "no demtrack.clock metadata")) return;
  const realtime = BigInt(clock.get("realtime_ns"));
  const offset = realtime - BigInt(clock.get("monotonic_ns"));
  check(file, realtime > wallBefore - 1000000000n && realtime < wallAfter + 1000000000n,
    `demtrack.clock realtime_ns ${realtime} is not within a second of the recording's wall clock ${wallBefore}..${wallAfter}`);

  const types = new Map();  // channel id -> protobufjs Type
  for (const [id, ch] of reader.channelsById) {
    if (ch.topic.endsWith("/packets")) {
      check(file, ch.messageEncoding === "demtrack.packet.v1", `${ch.topic}: raw packets expected`);
      continue;
    }
    const schema = reader.schemasById.get(ch.schemaId);
    if (!check(file, ch.messageEncoding === "protobuf" && schema?.encoding === "protobuf", `${ch.topic}: not protobuf (${ch.messageEncoding}, schema ${schema?.encoding})`)) continue;
    const set = descriptor.FileDescriptorSet.decode(schema.data);
    const root = protobuf.Root.fromDescriptor(set);
    const type = root.lookupType(schema.name);
    types.set(id, type);
    if (schema.name.startsWith("foxglove.")) compareFoxglove(file, type);
  }
  const count = new Map();
  let first, last;
  for await (const m of reader.readMessages()) {
    const ch = reader.channelsById.get(m.channelId);
    first = first === undefined || m.logTime < first ? m.logTime : first;
    last = last === undefined || m.logTime > last ? m.logTime : last;
    count.set(ch.topic, (count.get(ch.topic) ?? 0) + 1);
    const type = types.get(m.channelId);
    if (!type) continue;
    let v;
    try {
      v = type.toObject(type.decode(m.data), { longs: String, enums: String, defaults: true });
    } catch (e) {
      check(file, false, `${ch.topic}: message at ${m.logTime} does not decode as ${type.fullName}: ${e.message}`);
      continue;
    }
    // The monotonic time inside, the wall-clock time outside, one offset apart.
    if ("monotonic_ns" in v)
      check(file, BigInt(v.monotonic_ns) + offset === m.logTime, `${ch.topic}: log time ${m.logTime} is not monotonic_ns ${v.monotonic_ns} + ${offset}`);
    if (ch.topic === "/tf") {
      check(file, v.transforms.length > 0, "/tf: no transforms");
      for (const t of v.transforms) {
        check(file, toNs(t.timestamp) === m.logTime, "/tf: timestamp is not the log time");
        const n = Math.hypot(t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w);
        check(file, Math.abs(n - 1) < 1e-9, `/tf: rotation not unit (|q| = ${n})`);
      }
    } else if (ch.topic === "/agent/bones") {
      const e = v.entities[0];
      check(file, v.entities.length === 1 && e.frame_id === "world" && toNs(e.timestamp) === m.logTime, "/agent/bones: one entity in world at the log time");
      const l = e.lines[0];
      check(file, l.type === "LINE_LIST" && l.points.length > 10 && l.indices.length === 2 * (l.points.length - 1) && l.indices.every((i) => i < l.points.length), "/agent/bones: a point per joint, an index pair per bone");
    } else if (ch.topic === "/agent/root_pose") {
      const q = v.pose.orientation;
      check(file, v.frame_id === "world" && toNs(v.timestamp) === m.logTime && Math.abs(Math.hypot(q.x, q.y, q.z, q.w) - 1) < 1e-9, "/agent/root_pose: a unit pose in world at the log time");
    } else if (ch.topic === "/frames" || ch.topic === "/ground_truth") {
      check(file, v.joints.length > 10 && v.joints.every((j) => typeof j.name === "string" && j.name.length > 0 && Number.isFinite(j.angle_deg) && typeof j.orientation_valid === "boolean" && typeof j.pose_source === "string"), `${ch.topic}: joints with name, angle_deg, flags by name`);
    } else if (ch.topic.endsWith("/imu")) {
      check(file, v.angular_velocity_dps !== null && Number.isFinite(v.angular_velocity_dps.x), `${ch.topic}: angular_velocity_dps`);
    }
  }
  for (const [id, ch] of reader.channelsById) {
    const n = reader.statistics.channelMessageCounts.get(id) ?? 0n;
    check(file, BigInt(count.get(ch.topic) ?? 0) === n, `${ch.topic}: read ${count.get(ch.topic)} messages, statistics say ${n}`);
  }
  // Log times in the wall clock of the recording, not 1970.
  check(file, first > wallBefore - 1000000000n && first < wallAfter + 1000000000n, `first log time ${first} not within a second of the wall clock ${wallBefore}..${wallAfter}`);
  const topics = [...count.keys()];
  for (const t of ["/frames", "/tf", "/agent/bones", "/agent/root_pose", "/events"])
    check(file, topics.includes(t), `no ${t} messages`);
  check(file, topics.some((t) => t.endsWith("/imu")) && topics.some((t) => t.endsWith("/glove")), "no IMU or glove samples");
  const decoded = [...reader.channelsById.values()].filter((c) => types.has(c.id)).length;
  console.log(`${file}: ${reader.channelsById.size} channels, ${decoded} protobuf decoded (${[...count.values()].reduce((a, b) => a + b, 0)} messages), foxglove.* as published, log times ${first}..${last}`);
}

const [before, after, ...files] = process.argv.slice(2);
for (const f of files) {
  try {
    await checkFile(f, BigInt(before), BigInt(after));
  } catch (e) {
    failures.push(`${f}: ${e.stack}`);
  }
}
if (failures.length) {
  for (const f of failures) console.error("FAIL " + f);
  console.error(`${failures.length} encoding failures`);
  process.exit(1);
}
