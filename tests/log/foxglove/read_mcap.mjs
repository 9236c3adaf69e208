// Reads a Kestrel MCAP log with Foxglove's own decoders and checks it against expectations.
//   node read_mcap.mjs <file.mcap> <expected.json>
// Uses @mcap/core's indexed reader (what Foxglove opens files with) and its stream reader, both with
// CRC validation, and decodes geometry_msgs/msg/PoseStamped CDR with @foxglove/rosmsg2-serialization
// from the ros2msg schema text stored in the file. Exits 1 with a message on the first mismatch.
import { open, readFile } from "node:fs/promises";

import { parse as parseMessageDefinition } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { FileHandleReadable } from "@mcap/nodejs";
import { loadDecompressHandlers } from "@mcap/support";

const [file, expectedFile] = process.argv.slice(2);
if (!file || !expectedFile) {
  console.error("usage: node read_mcap.mjs <file.mcap> <expected.json>");
  process.exit(2);
}
const expected = JSON.parse(await readFile(expectedFile, "utf8"));
let failures = 0;
function check(condition, what) {
  if (!condition) {
    console.error(`MISMATCH: ${what}`);
    failures += 1;
  }
}
const decoder = new TextDecoder();

const decompressHandlers = await loadDecompressHandlers();
const handle = await open(file, "r");
try {
  // ---- Indexed reading (summary, chunk indexes, message indexes) ----
  const reader = await McapIndexedReader.Initialize({
    readable: new FileHandleReadable(handle),
    decompressHandlers,
  });
  console.log(`header: profile=${reader.header.profile} library=${reader.header.library}`);
  check(reader.header.profile === expected.profile, `profile ${reader.header.profile}`);
  check(reader.header.library === expected.library, `library ${reader.header.library}`);
  check(reader.statistics !== undefined, "statistics record present");
  const stats = reader.statistics;
  console.log(
    `statistics: messages=${stats?.messageCount} channels=${stats?.channelCount} ` +
      `chunks=${stats?.chunkCount} chunkIndexes=${reader.chunkIndexes.length}`,
  );
  check(stats?.messageCount === BigInt(expected.messageCount), `message count ${stats?.messageCount}`);
  check(reader.chunkIndexes.length === expected.chunkCount, `chunk count ${reader.chunkIndexes.length}`);
  check(reader.dataSectionCrc !== undefined && reader.dataSectionCrc !== 0, "data section CRC present");

  const readers = new Map();  // channel id -> MessageReader
  for (const [id, channel] of reader.channelsById) {
    const schema = reader.schemasById.get(channel.schemaId);
    const want = expected.topics[channel.topic];
    console.log(`channel ${id}: ${channel.topic} ${schema?.name} (${schema?.encoding}/${channel.messageEncoding})`);
    check(want !== undefined, `unexpected topic ${channel.topic}`);
    check(schema?.name === want?.schema, `schema of ${channel.topic}: ${schema?.name}`);
    check(schema?.encoding === "ros2msg", `schema encoding of ${channel.topic}`);
    check(channel.messageEncoding === "cdr", `message encoding of ${channel.topic}`);
    check(channel.metadata.has("offered_qos_profiles"), `offered_qos_profiles on ${channel.topic}`);
    check(stats?.channelMessageCounts.get(id) === BigInt(want?.count ?? -1),
          `count of ${channel.topic}: ${stats?.channelMessageCounts.get(id)}`);
    const definitions = parseMessageDefinition(decoder.decode(schema.data), { ros2: true });
    readers.set(id, new MessageReader(definitions));
  }

  const counts = {};
  const poses = [];
  let lastLogTime = -1n;
  for await (const message of reader.readMessages({ validateCrcs: true })) {
    const channel = reader.channelsById.get(message.channelId);
    counts[channel.topic] = (counts[channel.topic] ?? 0) + 1;
    check(message.logTime >= lastLogTime, "messages in log-time order");
    lastLogTime = message.logTime;
    const decoded = readers.get(message.channelId).readMessage(message.data);
    if (channel.topic === expected.poseTopic) poses.push({ logTime: message.logTime, decoded });
  }
  for (const [topic, want] of Object.entries(expected.topics)) {
    check(counts[topic] === want.count, `messages read on ${topic}: ${counts[topic]} != ${want.count}`);
  }
  check(poses.length === expected.poses.length, `pose count ${poses.length}`);
  for (let i = 0; i < Math.min(poses.length, expected.poses.length); ++i) {
    const got = poses[i].decoded;
    const want = expected.poses[i];
    const same =
      poses[i].logTime === BigInt(want.logTime) &&
      got.header.stamp.sec === want.sec && got.header.stamp.nanosec === want.nanosec &&
      got.header.frame_id === want.frame_id &&
      got.pose.position.x === want.x && got.pose.position.y === want.y &&
      got.pose.position.z === want.z && got.pose.orientation.x === want.qx &&
      got.pose.orientation.y === want.qy && got.pose.orientation.z === want.qz &&
      got.pose.orientation.w === want.qw;
    check(same, `pose ${i}: got ${JSON.stringify(got)} at ${poses[i].logTime}, want ${JSON.stringify(want)}`);
  }
  if (poses.length > 0) console.log(`first pose: ${JSON.stringify(poses[0].decoded)}`);

  let metadataSeen = 0;
  for await (const m of reader.readMetadata({ name: expected.metadata.name })) {
    metadataSeen += 1;
    for (const [k, v] of Object.entries(expected.metadata.entries)) {
      check(m.metadata.get(k) === v, `metadata ${k}=${m.metadata.get(k)}`);
    }
  }
  check(metadataSeen === 1, `metadata records named ${expected.metadata.name}: ${metadataSeen}`);
  let attachmentsSeen = 0;
  for await (const a of reader.readAttachments({ validateCrcs: true })) {
    attachmentsSeen += 1;
    check(a.name === expected.attachment?.name, `attachment name ${a.name}`);
    check(a.mediaType === expected.attachment?.mediaType, `attachment media type ${a.mediaType}`);
    check(decoder.decode(a.data) === expected.attachment?.text, "attachment text");
  }
  check(attachmentsSeen === (expected.attachment ? 1 : 0), `attachments: ${attachmentsSeen}`);

  // ---- Streaming reading of the whole file, with CRC validation ----
  const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  stream.append(new Uint8Array(await readFile(file)));
  const types = {};
  let record;
  let last;
  while ((record = stream.nextRecord()) !== undefined) {
    types[record.type] = (types[record.type] ?? 0) + 1;
    last = record.type;
  }
  console.log(`stream records: ${JSON.stringify(types)}`);
  check(stream.done(), "stream reader reached the end of the file");
  check(last === "Footer", `last record ${last}`);
  check(types.Message === expected.messageCount, `streamed messages ${types.Message}`);
  check(types.Chunk === undefined, "chunks are expanded by the stream reader");
  check(types.DataEnd === 1 && types.Statistics === 1, "DataEnd and Statistics once each");
} catch (error) {
  console.error(`ERROR: ${error?.stack ?? error}`);
  failures += 1;
} finally {
  await handle.close();
}
if (failures > 0) {
  console.error(`${failures} check(s) failed`);
  process.exit(1);
}
console.log("foxglove decoders: all checks passed");
