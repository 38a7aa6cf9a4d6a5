#!/usr/bin/env python3
"""Validates stance libraries and simulation logs with the official `mcap` Python reader and
`jsonschema`.

    python tests/python/validate_library.py FILE.mcap [FILE.mcap ...]

For each file: the CRCs check out (validate_crcs=True), the summary has chunk indexes and
statistics, every message validates against the schema of its channel (a JSON Schema for JSON
messages; for protobuf messages, the FileDescriptorSet the file carries, read by Google's
`protobuf` package: the message parses with no unknown field and only finite numbers), and the
metadata record and the input attachment are present. (tests/node/check_mcap.mjs checks the same
files against Foxglove's own published definitions.) Prints
"N passed, M failed" and exits non-zero on any failure.
"""

import json
import math
import sys

import jsonschema
from google.protobuf import descriptor_pb2, message_factory, unknown_fields
from mcap.reader import make_reader


def protobuf_class(schema):
    """The message class of a protobuf schema (a serialized FileDescriptorSet)."""
    fds = descriptor_pb2.FileDescriptorSet.FromString(schema.data)
    return message_factory.GetMessages(list(fds.file))[schema.name]


def protobuf_problems(msg, where):
    """Unknown fields and non-finite numbers anywhere in `msg`."""
    out = []
    if len(unknown_fields.UnknownFieldSet(msg)) > 0:
        out.append(f"{where}: unknown fields")
    for field, value in msg.ListFields():
        values = value if field.is_repeated else [value]
        for v in values:
            if field.type == field.TYPE_MESSAGE:
                out.extend(protobuf_problems(v, f"{where}.{field.name}"))
            elif isinstance(v, float) and not math.isfinite(v):
                out.append(f"{where}.{field.name} is {v}")
    return out


def check(path):
    problems = []
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        if summary is None:
            return [f"{path}: no summary"]
        if not summary.chunk_indexes:
            problems.append(f"{path}: no chunk indexes")
        if summary.statistics is None or summary.statistics.message_count == 0:
            problems.append(f"{path}: no statistics or no messages")
        validators = {}
        for sid, schema in summary.schemas.items():
            if schema.encoding == "protobuf":
                validators[sid] = (schema.name, protobuf_class(schema))
                continue
            if schema.encoding != "jsonschema":
                problems.append(f"{path}: schema {schema.name} has encoding {schema.encoding}")
                continue
            doc = json.loads(schema.data)
            jsonschema.Draft7Validator.check_schema(doc)
            validators[sid] = (schema.name, jsonschema.Draft7Validator(doc))
        count = 0
        for schema, channel, message in reader.iter_messages():
            if channel.message_encoding == "protobuf":
                name, cls = validators[schema.id]
                msg = cls.FromString(message.data)
                problems.extend(protobuf_problems(msg, f"{path}: {channel.topic} ({name})"))
                count += 1
                continue
            if channel.message_encoding != "json":
                problems.append(f"{path}: {channel.topic} is neither json nor protobuf")
                continue
            name, validator = validators[schema.id]
            data = json.loads(message.data)
            errors = list(validator.iter_errors(data))
            if errors:
                problems.append(
                    f"{path}: {channel.topic} message {message.sequence} ({name}):"
                    f" {errors[0].message}"
                )
            count += 1
        metadata = list(reader.iter_metadata())
        if not any(
            m.name == "stancekit" and m.metadata.get("generator") == "stancekit" for m in metadata
        ):
            problems.append(f"{path}: no stancekit metadata record")
        attachments = list(reader.iter_attachments())
        if not attachments:
            problems.append(f"{path}: no input attachment")
        if count != summary.statistics.message_count:
            problems.append(
                f"{path}: read {count} messages, statistics say {summary.statistics.message_count}"
            )
        print(
            f"{path}: {count} messages on {len(summary.channels)} channels,"
            f" {len(attachments)} attachments"
        )
    return problems


def main():
    passed = failed = 0
    for path in sys.argv[1:]:
        problems = check(path)
        for p in problems:
            print("FAIL", p)
        if problems:
            failed += 1
        else:
            passed += 1
    print(f"{passed} passed, {failed} failed")
    sys.exit(1 if failed or not passed else 0)


if __name__ == "__main__":
    main()
