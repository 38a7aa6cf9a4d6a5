// Reads stancekit's MCAP files with the official TypeScript reader (@mcap/core, decompression by
// @mcap/support) and checks every message against definitions that are not the project's own:
//   - the file streams with CRC checks, and its index (summary) gives the same messages;
//   - every foxglove.* message decodes with the .proto generated from Foxglove's published
//     definitions (@foxglove/schemas), re-encodes to the same bytes (no unknown or misnumbered
//     field), and, as an object, validates against Foxglove's JSON Schema (every field present);
//     a JSON-encoded foxglove.* message validates against the same JSON Schema;
//   - every other protobuf message decodes with the schema the file carries, with finite numbers.
// Usage: node tests/node/check_mcap.mjs FILE.mcap... (exit 1 on the first file that fails).
import { readFile } from "node:fs/promises";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { loadDecompressHandlers, protobufFromBinaryDescriptor } from "@mcap/support";
import { createRequire } from "node:module";
import protobuf from "protobufjs";
import Ajv from "ajv";

const require = createRequire(import.meta.url);
const internal = require("@foxglove/schemas/internal");
const jsonSchemas = require("@foxglove/schemas/jsonschema");

// Foxglove's protobuf definitions, generated from its own schema definitions.
const root = new protobuf.Root();
for (const name of ["timestamp", "duration"]) {
  protobuf.parse(
    `syntax = "proto3"; package google.protobuf; ${
      name === "timestamp"
        ? "message Timestamp { int64 seconds = 1; int32 nanos = 2; }"
        : "message Duration { int64 seconds = 1; int32 nanos = 2; }"
    }`,
    root,
  );
}
for (const schema of Object.values(internal.foxgloveMessageSchemas)) {
  if (schema.protoEquivalent != undefined) {
    continue;
  }
  const nested = Object.values(internal.foxgloveEnumSchemas).filter(
    (e) => e.parentSchemaName === schema.name,
  );
  protobuf.parse(internal.generateProto(schema, nested), root, { keepCase: true });
}
root.resolveAll();

const ajv = new Ajv({ strict: false, allErrors: true });
const validators = new Map();
function validator(name) {
  const short = name.replace(/^foxglove\./, "");
  if (!validators.has(short)) {
    const schema = jsonSchemas[short];
    if (schema == undefined) {
      throw new Error(`no Foxglove JSON Schema for ${name}`);
    }
    validators.set(short, ajv.compile(schema));
  }
  return validators.get(short);
}

// protobufjs objects to Foxglove's JSON shape: Timestamp and Duration as {sec, nsec}.
function toFoxgloveJson(value, type) {
  if (type.fullName === ".google.protobuf.Timestamp" || type.fullName === ".google.protobuf.Duration") {
    return { sec: Number(value.seconds ?? 0), nsec: Number(value.nanos ?? 0) };
  }
  const out = {};
  for (const field of type.fieldsArray) {
    const v = value[field.name];
    const sub = field.resolvedType;
    if (sub instanceof protobuf.Type) {
      if (field.repeated) {
        out[field.name] = (v ?? []).map((x) => toFoxgloveJson(x, sub));
      } else if (v != undefined) {
        out[field.name] = toFoxgloveJson(v, sub);
      } else {
        out[field.name] = toFoxgloveJson({}, sub);
      }
    } else {
      out[field.name] = v;
    }
  }
  return out;
}

function finiteNumbers(value, path, problems) {
  if (typeof value === "number") {
    if (!Number.isFinite(value)) {
      problems.push(`${path} is ${value}`);
    }
  } else if (Array.isArray(value)) {
    value.forEach((v, i) => finiteNumbers(v, `${path}[${i}]`, problems));
  } else if (value != undefined && typeof value === "object") {
    for (const [k, v] of Object.entries(value)) {
      finiteNumbers(v, `${path}.${k}`, problems);
    }
  }
}

function equalBytes(a, b) {
  return a.length === b.length && a.every((x, i) => x === b[i]);
}

async function check(path, decompressHandlers) {
  const bytes = new Uint8Array(await readFile(path));
  // 1. Stream with CRCs.
  const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  stream.append(bytes);
  const schemas = new Map();
  const channels = new Map();
  const counts = new Map();
  let streamed = 0;
  let checked = 0;
  const decoders = new Map();
  for (let record; (record = stream.nextRecord()) != undefined; ) {
    if (record.type === "Schema") {
      schemas.set(record.id, record);
    } else if (record.type === "Channel") {
      channels.set(record.id, record);
    } else if (record.type === "Message") {
      streamed += 1;
      const channel = channels.get(record.channelId);
      const schema = schemas.get(channel.schemaId);
      counts.set(channel.topic, (counts.get(channel.topic) ?? 0) + 1);
      const where = `${path}: ${channel.topic} message ${counts.get(channel.topic)}`;
      if (schema.name.startsWith("foxglove.")) {
        if (channel.messageEncoding === "protobuf") {
          const type = root.lookupType(schema.name);
          const decoded = type.decode(record.data);
          const again = type.encode(decoded).finish();
          if (!equalBytes(again, record.data)) {
            throw new Error(`${where}: re-encoding with Foxglove's .proto changes the bytes`);
          }
          const object = type.toObject(decoded, { defaults: true, arrays: true, longs: Number, enums: Number });
          const json = toFoxgloveJson(object, type);
          const validate = validator(schema.name);
          if (!validate(json)) {
            throw new Error(`${where}: ${ajv.errorsText(validate.errors)}`);
          }
        } else if (channel.messageEncoding === "json") {
          const json = JSON.parse(new TextDecoder().decode(record.data));
          const validate = validator(schema.name);
          if (!validate(json)) {
            throw new Error(`${where}: ${ajv.errorsText(validate.errors)}`);
          }
        } else {
          throw new Error(`${where}: encoding ${channel.messageEncoding}`);
        }
        checked += 1;
      } else if (channel.messageEncoding === "protobuf") {
        if (!decoders.has(schema.id)) {
          decoders.set(schema.id, protobufFromBinaryDescriptor(schema.data).lookupType(schema.name));
        }
        const type = decoders.get(schema.id);
        const object = type.toObject(type.decode(record.data), { defaults: true, arrays: true });
        const problems = [];
        finiteNumbers(object, channel.topic, problems);
        if (problems.length > 0) {
          throw new Error(`${where}: ${problems.join(", ")}`);
        }
      } else if (channel.messageEncoding === "json") {
        JSON.parse(new TextDecoder().decode(record.data));
      }
    }
  }
  if (!stream.done()) {
    throw new Error(`${path}: the stream did not reach its footer`);
  }
  // 2. The index gives the same messages.
  const readable = {
    size: async () => BigInt(bytes.length),
    read: async (offset, size) => bytes.subarray(Number(offset), Number(offset + size)),
  };
  const indexed = await McapIndexedReader.Initialize({ readable, decompressHandlers });
  let fromIndex = 0;
  for await (const _ of indexed.readMessages({ validateCrcs: true })) {
    fromIndex += 1;
  }
  if (fromIndex !== streamed) {
    throw new Error(`${path}: ${streamed} messages streamed, ${fromIndex} through the index`);
  }
  const summary = indexed.statistics?.messageCount;
  if (summary != undefined && Number(summary) !== streamed) {
    throw new Error(`${path}: statistics say ${summary} messages, ${streamed} streamed`);
  }
  console.log(
    `${path}: ${streamed} messages on ${channels.size} channels read by @mcap/core, ${checked} foxglove.* messages valid against Foxglove's schemas`,
  );
}

const files = process.argv.slice(2);
if (files.length === 0) {
  console.error("usage: node tests/node/check_mcap.mjs FILE.mcap...");
  process.exit(2);
}
const decompressHandlers = await loadDecompressHandlers();
try {
  for (const f of files) {
    await check(f, decompressHandlers);
  }
} catch (e) {
  console.error(e instanceof Error ? e.message : String(e));
  process.exit(1);
}
