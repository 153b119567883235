// Reads MCAP files written by demtrack with the reference TypeScript
// implementation (@mcap/core, decompression from @mcap/support) and checks
// each against the JSON manifest our writer program put next to it.
// Usage: node check.mjs <file.mcap>...   (manifest: same name, .json)
// Exit status 0 only if every check of every file passed.
import { readFile } from "node:fs/promises";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { loadDecompressHandlers } from "@mcap/support";
import { crc32, crc32Init, crc32Update, crc32Final } from "@foxglove/crc";

const failures = [];
function check(file, cond, what) {
  if (!cond) failures.push(`${file}: ${what}`);
}

function bufferReadable(buf) {
  return {
    size: async () => BigInt(buf.byteLength),
    read: async (offset, length) => {
      const start = Number(offset);
      const end = start + Number(length);
      if (end > buf.byteLength) throw new Error(`read past end: ${start}+${length}`);
      return buf.subarray(start, end);
    },
  };
}

function mapOf(m) {
  return Object.fromEntries([...m.entries()].sort(([a], [b]) => (a < b ? -1 : a > b ? 1 : 0)));
}

function checkJson(file, topic, data) {
  let v;
  try {
    v = JSON.parse(new TextDecoder().decode(data));
  } catch (e) {
    check(file, false, `${topic}: message is not JSON (${e.message})`);
    return;
  }
  if (topic === "/tf") {
    check(file, Array.isArray(v.transforms) && v.transforms.length > 0, "/tf: no transforms array");
    for (const t of v.transforms ?? []) {
      const nums = [t.translation?.x, t.translation?.y, t.translation?.z, t.rotation?.x, t.rotation?.y, t.rotation?.z, t.rotation?.w];
      check(file, nums.every((x) => typeof x === "number" && Number.isFinite(x)), "/tf: translation/rotation not finite numbers");
      const n = Math.hypot(t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w);
      check(file, Math.abs(n - 1) < 1e-9, `/tf: rotation not unit (|q| = ${n})`);
      check(file, typeof t.parent_frame_id === "string" && typeof t.child_frame_id === "string", "/tf: frame ids");
      check(file, Number.isInteger(t.timestamp?.sec) && Number.isInteger(t.timestamp?.nsec) && t.timestamp.nsec < 1e9, "/tf: timestamp");
    }
  } else if (topic === "/events") {
    check(file, ["state", "error"].includes(v.kind) && typeof v.message === "string" && Number.isInteger(v.t_ns), "/events: fields");
  }
}

async function checkFile(file) {
  const buf = new Uint8Array(await readFile(file));
  const expect = JSON.parse(await readFile(file.replace(/\.mcap$/, ".json"), "utf8"));
  const decompressHandlers = await loadDecompressHandlers();

  // --- indexed reader: footer, summary CRC, summary, indexes
  const reader = await McapIndexedReader.Initialize({ readable: bufferReadable(buf), decompressHandlers });
  const st = reader.statistics;
  check(file, st !== undefined, "no statistics record");
  check(file, st && st.messageCount === BigInt(expect.messageCount), `statistics.messageCount ${st?.messageCount}, expected ${expect.messageCount}`);
  check(file, st && st.chunkCount === expect.chunkCount, `statistics.chunkCount ${st?.chunkCount}, expected ${expect.chunkCount}`);
  check(file, reader.chunkIndexes.length === expect.chunkCount, `${reader.chunkIndexes.length} chunk indexes, expected ${expect.chunkCount}`);
  check(file, st && st.channelCount === expect.channels.length, "statistics.channelCount");
  check(file, st && st.schemaCount === expect.schemas.length, "statistics.schemaCount");
  check(file, st && st.attachmentCount === expect.attachments.length, "statistics.attachmentCount");
  check(file, st && st.metadataCount === expect.metadata.length, "statistics.metadataCount");
  check(file, st && st.messageStartTime === BigInt(expect.messageStartTime), "statistics.messageStartTime");
  check(file, st && st.messageEndTime === BigInt(expect.messageEndTime), "statistics.messageEndTime");
  for (const ci of reader.chunkIndexes) {
    check(file, ci.compression === expect.compression, `chunk at ${ci.chunkStartOffset} compression "${ci.compression}"`);
    check(file, ci.messageIndexOffsets.size > 0, `chunk at ${ci.chunkStartOffset} has no message index offsets`);
  }
  check(file, reader.schemasById.size === expect.schemas.length, `${reader.schemasById.size} schemas, expected ${expect.schemas.length}`);
  for (const s of expect.schemas) {
    const got = reader.schemasById.get(s.id);
    check(file, got && got.name === s.name && got.encoding === s.encoding && got.data.byteLength === s.dataLength, `schema ${s.id} (${s.name})`);
    if (got && got.encoding === "jsonschema") {
      try {
        JSON.parse(new TextDecoder().decode(got.data));
      } catch (e) {
        check(file, false, `schema ${s.name}: JSON schema does not parse (${e.message})`);
      }
    }
  }
  check(file, reader.channelsById.size === expect.channels.length, `${reader.channelsById.size} channels, expected ${expect.channels.length}`);
  for (const c of expect.channels) {
    const got = reader.channelsById.get(c.id);
    check(file, got && got.topic === c.topic && got.schemaId === c.schemaId && got.messageEncoding === c.messageEncoding, `channel ${c.id} (${c.topic})`);
    check(file, got && JSON.stringify(mapOf(got.metadata)) === JSON.stringify(c.metadata), `channel ${c.id} metadata`);
    check(file, st && st.channelMessageCounts.get(c.id) === BigInt(c.count), `statistics count of channel ${c.id}: ${st?.channelMessageCounts.get(c.id)}, expected ${c.count}`);
  }
  const tf = [...reader.channelsById.values()].find((c) => c.topic === "/tf");
  if (tf) {
    const s = reader.schemasById.get(tf.schemaId);
    check(file, s?.name === "foxglove.FrameTransforms" && s?.encoding === "protobuf" && tf.messageEncoding === "protobuf", "/tf is not foxglove.FrameTransforms/protobuf");
  }

  // Messages through the index, in log-time order, with chunk CRCs checked.
  const counts = new Map();
  const perChannel = new Map();
  let last = -1n;
  let ordered = true;
  for await (const m of reader.readMessages({ validateCrcs: true })) {
    counts.set(m.channelId, (counts.get(m.channelId) ?? 0) + 1);
    if (!perChannel.has(m.channelId)) perChannel.set(m.channelId, []);
    perChannel.get(m.channelId).push(m);
    if (m.logTime < last) ordered = false;
    last = m.logTime;
    const topic = reader.channelsById.get(m.channelId).topic;
    if (reader.channelsById.get(m.channelId).messageEncoding === "json") checkJson(file, topic, m.data);
  }
  check(file, ordered, "indexed readMessages not in log-time order");
  const digestOf = (msgs) => {
    let crc = crc32Init();
    for (const m of [...msgs].sort((a, b) => a.sequence - b.sequence)) crc = crc32Update(crc, m.data);
    return crc32Final(crc);
  };
  let total = 0;
  for (const c of expect.channels) {
    total += counts.get(c.id) ?? 0;
    check(file, (counts.get(c.id) ?? 0) === c.count, `indexed: channel ${c.id} ${c.topic} has ${counts.get(c.id) ?? 0} messages, expected ${c.count}`);
    if (c.count > 0) check(file, digestOf(perChannel.get(c.id) ?? []) === c.digest, `indexed: channel ${c.id} data digest differs`);
  }
  check(file, total === expect.messageCount, `indexed: ${total} messages, expected ${expect.messageCount}`);

  const atts = [];
  for await (const a of reader.readAttachments({ validateCrcs: true })) atts.push(a);
  check(file, atts.length === expect.attachments.length, `${atts.length} attachments, expected ${expect.attachments.length}`);
  for (const a of expect.attachments) {
    const got = atts.find((x) => x.name === a.name);
    check(file, got && got.mediaType === a.mediaType && got.data.byteLength === a.size, `attachment ${a.name}`);
  }
  const metas = [];
  for await (const m of reader.readMetadata()) metas.push(m);
  check(file, metas.length === expect.metadata.length, `${metas.length} metadata records, expected ${expect.metadata.length}`);
  for (const m of expect.metadata) {
    const got = metas.find((x) => x.name === m.name);
    check(file, got && JSON.stringify(mapOf(got.metadata)) === JSON.stringify(m.metadata), `metadata ${m.name}`);
  }

  // --- streaming reader: every record in file order, in 4 KiB pieces
  const stream = new McapStreamReader({ includeChunks: true, decompressHandlers, validateCrcs: true });
  const kinds = new Map();
  const streamCounts = new Map();
  const streamPerChannel = new Map();
  let dataEnd;
  let footer;
  let offset = 0;
  for (let i = 0; i < buf.byteLength; i += 4096) {
    stream.append(buf.subarray(i, Math.min(buf.byteLength, i + 4096)));
    for (let r; (r = stream.nextRecord()); ) {
      kinds.set(r.type, (kinds.get(r.type) ?? 0) + 1);
      if (r.type === "Message") {
        streamCounts.set(r.channelId, (streamCounts.get(r.channelId) ?? 0) + 1);
        if (!streamPerChannel.has(r.channelId)) streamPerChannel.set(r.channelId, []);
        streamPerChannel.get(r.channelId).push(r);
      }
      if (r.type === "DataEnd") dataEnd = r;
      if (r.type === "Footer") footer = r;
    }
    offset = i;
  }
  void offset;
  check(file, stream.done(), "streaming reader did not reach a valid end of file");
  check(file, (kinds.get("Chunk") ?? 0) === expect.chunkCount, `stream: ${kinds.get("Chunk") ?? 0} chunks, expected ${expect.chunkCount}`);
  check(file, (kinds.get("MessageIndex") ?? 0) >= expect.chunkCount, "stream: fewer message indexes than chunks");
  check(file, (kinds.get("ChunkIndex") ?? 0) === expect.chunkCount, "stream: chunk index count");
  check(file, (kinds.get("Statistics") ?? 0) === 1, "stream: statistics count");
  check(file, (kinds.get("SummaryOffset") ?? 0) > 0, "stream: no summary offsets");
  for (const c of expect.channels) {
    check(file, (streamCounts.get(c.id) ?? 0) === c.count, `stream: channel ${c.id} has ${streamCounts.get(c.id) ?? 0} messages, expected ${c.count}`);
    if (c.count > 0) check(file, digestOf(streamPerChannel.get(c.id) ?? []) === c.digest, `stream: channel ${c.id} data digest differs`);
  }
  // CRCs computed here, independently of both readers.
  check(file, dataEnd !== undefined, "stream: no DataEnd record");
  if (dataEnd) {
    const crc = crc32(buf.subarray(0, Number(reader.dataEndOffset)));
    check(file, dataEnd.dataSectionCrc !== 0 && dataEnd.dataSectionCrc === crc, `data section CRC ${dataEnd.dataSectionCrc}, bytes give ${crc}`);
  }
  check(file, footer && footer.summaryCrc !== 0, "footer has no summary CRC");
  console.log(`${file}: ${expect.messageCount} messages on ${expect.channels.length} channels, ${expect.chunkCount} ${expect.compression || "uncompressed"} chunks, ${atts.length} attachments, ${metas.length} metadata: read by @mcap/core (indexed + streaming)`);
}

const files = process.argv.slice(2);
if (files.length === 0) {
  console.error("usage: node check.mjs <file.mcap>...");
  process.exit(2);
}
for (const f of files) {
  try {
    await checkFile(f);
  } catch (e) {
    failures.push(`${f}: @mcap/core threw: ${e.message}`);
  }
}
if (failures.length > 0) {
  for (const f of failures.slice(0, 50)) console.error("FAIL " + f);
  console.error(`${failures.length} conformance failures`);
  process.exit(1);
}
console.log(`conformance: ${files.length} files pass`);
