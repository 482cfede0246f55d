// Reads an MCAP file as Foxglove does — @mcap/core's McapIndexedReader (summary, chunk and
// message indexes, CRCs), ros2msg schemas parsed by @foxglove/rosmsg and CDR messages decoded by
// @foxglove/rosmsg2-serialization, JSON messages parsed — and prints, as JSON on stdout, per
// topic: schema name and encoding, message count, log times in order or not, and the decoded
// messages at the indices asked for (argv[3], comma-separated; negative counts from the end);
// plus Foxglove's official JSON schemas (@foxglove/schemas) of the foxglove.* schemas it saw.
//   node check_mcap.js run.mcap 0,-1
"use strict";
const fs = require("fs");
const { McapIndexedReader } = require("@mcap/core");
const { parse } = require("@foxglove/rosmsg");
const { MessageReader } = require("@foxglove/rosmsg2-serialization");
const foxgloveSchemas = require("@foxglove/schemas/jsonschema");

async function main() {
  const [path, which = "0,-1"] = process.argv.slice(2);
  const fd = fs.openSync(path, "r");
  const readable = {
    size: async () => BigInt(fs.fstatSync(fd).size),
    read: async (offset, length) => {
      const buf = Buffer.alloc(Number(length));
      fs.readSync(fd, buf, 0, Number(length), Number(offset));
      return new Uint8Array(buf.buffer, buf.byteOffset, buf.byteLength);
    },
  };
  const reader = await McapIndexedReader.Initialize({ readable });
  const decoders = new Map();
  const out = { topics: {}, official_schemas: {} };
  for (const [id, channel] of reader.channelsById) {
    const schema = reader.schemasById.get(channel.schemaId);
    const text = new TextDecoder().decode(schema.data);
    let decode;
    if (schema.encoding === "ros2msg" && channel.messageEncoding === "cdr") {
      const r = new MessageReader(parse(text, { ros2: true }));
      decode = (data) => r.readMessage(data);
    } else if (schema.encoding === "jsonschema" && channel.messageEncoding === "json") {
      decode = (data) => JSON.parse(new TextDecoder().decode(data));
    } else {
      throw new Error(`${channel.topic}: no decoder for ${schema.encoding}/${channel.messageEncoding}`);
    }
    decoders.set(id, decode);
    out.topics[channel.topic] = { schema: schema.name, schema_encoding: schema.encoding,
      message_encoding: channel.messageEncoding, messages: [], count: 0, in_order: true, last_ns: null };
    const short = schema.name.startsWith("foxglove.") ? schema.name.slice("foxglove.".length) : null;
    if (short && foxgloveSchemas[short]) {
      out.official_schemas[schema.name] = { official: foxgloveSchemas[short], in_file: JSON.parse(text) };
    }
  }
  const all = new Map();
  for await (const m of reader.readMessages()) {  // in log-time order, through the indexes
    const ch = reader.channelsById.get(m.channelId);
    const t = out.topics[ch.topic];
    const ns = m.logTime.toString();
    if (t.last_ns !== null && BigInt(ns) < BigInt(t.last_ns)) t.in_order = false;
    t.last_ns = ns;
    t.count += 1;
    if (!all.has(ch.topic)) all.set(ch.topic, []);
    all.get(ch.topic).push([m.channelId, ns, m.data]);
  }
  const picks = which.split(",").map(Number);
  for (const [topic, msgs] of all) {
    for (const k of picks) {
      const i = k < 0 ? msgs.length + k : k;
      if (i < 0 || i >= msgs.length) continue;
      const [cid, ns, data] = msgs[i];
      out.topics[topic].messages.push({ index: i, log_time_ns: ns, decoded: decoders.get(cid)(data) });
    }
  }
  process.stdout.write(JSON.stringify(out, (k, v) => (typeof v === "bigint" ? v.toString() : v)));
}

main().catch((err) => {
  process.stderr.write(`check_mcap: ${err.stack || err}\n`);
  process.exit(1);
});
