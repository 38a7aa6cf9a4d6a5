#!/usr/bin/env python3
"""Writes a generated walking motion of N stances on flat ground (feet 15 cm steps, one contact
added or removed at a time), for throughput figures of `stancekit precompute`:

    python3 scripts/walk_motion.py 1000 > target/walk_1000.toml
"""

import sys

n = int(sys.argv[1]) if len(sys.argv) > 1 else 1000


def sole(name, x, y):
    pts = [
        [x + 0.12, y + 0.07, 0],
        [x - 0.12, y + 0.07, 0],
        [x - 0.12, y - 0.07, 0],
        [x + 0.12, y - 0.07, 0],
    ]
    return f'[[contacts]]\nname = "{name}"\nfriction = 0.7\npoints = {pts}\nnormal = [0, 0, 1]\n'


out = [f'name = "walk_{n}"', "mass = 58.0", "[settings]", "precision = 1e-3", ""]
for k in range(n // 2 + 2):
    out.append(sole(f"L{k}", 0.15 * k, 0.1))
    out.append(sole(f"R{k}", 0.15 * k + 0.075, -0.1))
seq, cur, left, right = [], ["L0", "R0"], 0, 0
seq.append(list(cur))
while len(seq) < n:
    for step in ("-L", "+L", "-R", "+R"):
        if len(seq) >= n:
            break
        if step == "-L":
            cur.remove(f"L{left}")
            left += 1
        elif step == "+L":
            cur.append(f"L{left}")
        elif step == "-R":
            cur.remove(f"R{right}")
            right += 1
        else:
            cur.append(f"R{right}")
        seq.append(list(cur))
for i, s in enumerate(seq):
    names = ", ".join(f'"{c}"' for c in s)
    out.append(f'[[stances]]\nname = "s{i}"\ncontacts = [{names}]\n')
print("\n".join(out))
