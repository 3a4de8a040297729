"""A block of log lines -> which lines are one plain, valid sentence (numpy, no loop).

``plain_lines(lines)`` marks the lines that the slow path (``LineAssembler`` framing,
``split_checksum``, the printable check) would accept unchanged as one sentence: from
the line's first ``$``, ``!`` or ``\\`` (after a logger prefix, if any) a sentence that
starts with ``$`` or ``!``, holds no other ``$``, ``!`` or ``\\``, only printable ASCII,
6 to 4096 characters, and ends in ``*hh`` whose hex equals the XOR of the characters
between the start and the ``*``. The XOR of every line comes from one
running XOR over the block (xor of a[s:e] = X[e] ^ X[s]), the counts from running
sums, so the checksum costs no Python per line. Every other line takes the slow path.
"""

from __future__ import annotations

import numpy as np

_HEX = np.full(256, -4096, np.int32)
for _c in "0123456789abcdefABCDEF":
    _HEX[ord(_c)] = int(_c, 16)
_SPECIAL = np.zeros(256, np.int32)
_SPECIAL[[ord("$"), ord("!"), ord("\\")]] = 1
_BAD = np.ones(256, np.int32)
_BAD[32:127] = 0


def plain_lines(lines: list[bytes]) -> list[int]:
    """Per line: where its one plain valid sentence starts (0, or after a logger prefix
    that holds no ``$ ! \\``), or -1 for a line the slow path must see."""
    n = len(lines)
    if not n:
        return []
    buf = b"\n".join(lines) + b"\n" * 8  # the padding keeps the masked indexes inside
    a = np.frombuffer(buf, np.uint8)
    lens = np.fromiter(map(len, lines), np.int64, n)
    starts = np.zeros(n, np.int64)
    np.cumsum(lens[:-1] + 1, out=starts[1:])
    ends = starts + lens  # exclusive
    special_at = _SPECIAL[a]
    where = np.flatnonzero(special_at)
    if not len(where):
        return [-1] * n
    k = np.searchsorted(where, starts)  # the first $ ! \ at or after each line's start
    first = np.where(k < len(where), where[np.minimum(k, len(where) - 1)], len(a))
    ok = first < ends
    s = np.where(ok, first, 0)
    ok &= (ends - s >= 6) & (ends - s <= 4096)
    s = np.where(ok, s, 0)
    e = np.where(ok, ends, 6)
    c0 = a[s]
    ok &= (c0 == 36) | (c0 == 33)
    ok &= a[e - 3] == 42
    special = np.zeros(len(a) + 1, np.int32)
    np.cumsum(special_at, out=special[1:])
    ok &= special[e] - special[s] == 1
    bad = np.zeros(len(a) + 1, np.int32)
    np.cumsum(_BAD[a], out=bad[1:])
    ok &= bad[e] == bad[s]
    x = np.zeros(len(a) + 1, np.uint8)
    np.bitwise_xor.accumulate(a, out=x[1:])
    want = _HEX[a[e - 2]] * 16 + _HEX[a[e - 1]]
    ok &= want == (x[e - 3] ^ x[s + 1]).astype(np.int32)
    return np.where(ok, s - starts, -1).tolist()
