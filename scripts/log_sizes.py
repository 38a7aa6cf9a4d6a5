"""Sizes of the shipped scenarios' run logs in each encoding, for the README's table.

    python3 scripts/log_sizes.py [path/to/stancekit]

Runs `stancekit simulate` on every scenario in assets/scenarios three times (the default
protobuf log, `--log-exact`, `--log-json`) and prints their sizes in bytes, with the size of the
protobuf log's channels that the JSON log also has (`/stancekit/*` and `/view/polygon`, copied
into an MCAP of their own with zstd chunks, as the file's are). Needs the `mcap` package.
"""

import subprocess
import sys
import tempfile
from pathlib import Path

from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

ROOT = Path(__file__).resolve().parent.parent


def same_channels(src: Path, dst: Path) -> int:
    """Copies the channels a JSON log also has into `dst`; returns its size (bytes)."""
    with open(src, "rb") as f, open(dst, "wb") as o:
        reader = make_reader(f)
        writer = Writer(o, compression=CompressionType.ZSTD)
        writer.start()
        summary = reader.get_summary()
        schemas, channels = {}, {}
        for cid, ch in summary.channels.items():
            if not (ch.topic.startswith("/stancekit/") or ch.topic == "/view/polygon"):
                continue
            s = summary.schemas[ch.schema_id]
            if s.id not in schemas:
                schemas[s.id] = writer.register_schema(s.name, s.encoding, s.data)
            channels[cid] = writer.register_channel(ch.topic, ch.message_encoding, schemas[s.id])
        for _, ch, msg in reader.iter_messages():
            if ch.id in channels:
                writer.add_message(
                    channels[ch.id], msg.log_time, msg.data, msg.publish_time, msg.sequence
                )
        writer.finish()
    return dst.stat().st_size


def share(n: int, of: int) -> str:
    """`n` bytes and its share of `of`."""
    return f"{n:,} ({100 * n / of:.0f}%)"


def main() -> None:
    cli = sys.argv[1] if len(sys.argv) > 1 else str(ROOT / "target" / "release" / "stancekit")
    head = "| scenario | JSON log | protobuf (default) | of which the JSON log's channels "
    print(head + "| `--log-exact` |")
    print("|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for scenario in sorted((ROOT / "assets" / "scenarios").glob("*.toml")):
            sizes = {}
            for label, flags in [
                ("default", []),
                ("exact", ["--log-exact"]),
                ("json", ["--log-json"]),
            ]:
                out = Path(tmp) / f"{scenario.stem}.{label}.mcap"
                subprocess.run(
                    [cli, "simulate", str(scenario), "-o", str(out), "-q", *flags], check=True
                )
                sizes[label] = out.stat().st_size
            same = same_channels(
                Path(tmp) / f"{scenario.stem}.default.mcap", Path(tmp) / "same.mcap"
            )
            j = sizes["json"]

            row = [f"`{scenario.stem}`", f"{j:,}", share(sizes["default"], j), share(same, j)]
            print("| " + " | ".join([*row, share(sizes["exact"], j)]) + " |")


if __name__ == "__main__":
    main()
