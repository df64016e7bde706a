#!/usr/bin/env python3
"""Lists Rust files over 400 lines (all of each, its unit tests too) and functions over 80 lines
(unit tests aside), for the layout rule. Exit 1 if any. Functions are found by rustfmt's layout:
`fn` at some indent, closed by `}` at it."""
import re, sys, pathlib

MAX_FILE, MAX_FN = 400, 80
roots = [pathlib.Path(a) for a in sys.argv[1:]] or [pathlib.Path("src")]
files = sorted(f for r in roots for f in ([r] if r.is_file() else r.rglob("*.rs")))
bad = []
for p in files:
    lines = p.read_text().split("\n")
    # The file counts whole, as `wc -l` does; a function in its unit tests does not count.
    total = len(lines) - (1 if lines and lines[-1] == "" else 0)
    if total > MAX_FILE:
        bad.append(f"{p}: {total} lines (at most {MAX_FILE})")
    end = next((i for i, l in enumerate(lines) if l.startswith("#[cfg(test)]")), len(lines))
    for i, l in enumerate(lines[:end]):
        m = re.match(r"^(\s*)(pub(\([a-z]+\))? )?(async )?(const )?(unsafe )?fn (\w+)", l)
        if not m or l.rstrip().endswith(";") or l.rstrip().endswith("{{"):
            continue
        indent = m.group(1)
        for j in range(i, end):
            if lines[j] == indent + "}":
                if j - i + 1 > MAX_FN:
                    bad.append(f"{p}:{i+1}: fn {m.group(7)} is {j-i+1} lines (at most {MAX_FN})")
                break
names = " ".join(map(str, roots))
print("\n".join(bad) if bad else f"{names}: no file over {MAX_FILE} lines, no function over {MAX_FN}")
sys.exit(1 if bad else 0)
