#!/usr/bin/env python3
"""Copies every `api/examples/*.json` file into `openapi.yaml` where the spec inlines it.

An inlined example is a `value:` that follows an `x-file: api/examples/NAME.json` line
at the same indentation; its block is replaced by the file's JSON (valid YAML), so the
contract test's "the inlined copy equals the file" holds. Run it after
`ARMPLAN_BLESS_EXAMPLES=1 cargo test --test service examples` rewrote the files.
Usage: python3 scripts/sync-examples.py [openapi.yaml]
"""
import json
import re
import sys
from pathlib import Path

root = Path(__file__).resolve().parent.parent
spec = Path(sys.argv[1]) if len(sys.argv) > 1 else root / "openapi.yaml"
lines = spec.read_text().split("\n")
out, i, copied = [], 0, 0
while i < len(lines):
    line = lines[i]
    out.append(line)
    m = re.match(r"^(\s*)x-file: (\S+)$", line)
    if m and i + 1 < len(lines) and lines[i + 1] == f"{m.group(1)}value:":
        indent = len(m.group(1))
        out.append(lines[i + 1])
        i += 2
        # Skip the old block: lines indented deeper than `value:`, and blank lines
        # inside it (not the blank lines that end it).
        def deeper(k):
            line = lines[k]
            return line.strip() != "" and len(line) - len(line.lstrip()) > indent

        while i < len(lines):
            if deeper(i):
                i += 1
                continue
            j = next((k for k in range(i, len(lines)) if lines[k].strip()), len(lines))
            if lines[i].strip() == "" and j < len(lines) and deeper(j):
                i = j
                continue
            break
        value = json.loads((root / m.group(2)).read_text())
        text = json.dumps(value, indent=2, ensure_ascii=False)
        out.extend(" " * (indent + 2) + t for t in text.split("\n"))
        copied += 1
        continue
    i += 1
spec.write_text("\n".join(out))
print(f"{copied} inlined examples copied into {spec}")
