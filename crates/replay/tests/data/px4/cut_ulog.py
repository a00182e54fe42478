#!/usr/bin/env python3
"""Cut a PX4 ULog down to a few topics and a time window, keeping it a valid ULog.

Usage: cut_ulog.py IN.ulg OUT.ulg T_START_S T_END_S TOPIC [TOPIC ...]

Keeps the 16-byte header and every definition/info/parameter record ('B', 'F', 'I', 'M', 'P',
'Q'), every subscription ('A'), and of the data records ('D') only those of the given topics
whose timestamp (the first field, µs) lies in [T_START_S, T_END_S]. Logged strings ('L', 'C'),
sync ('S') and dropout ('O') records are dropped. Records are copied byte for byte, so the
result parses exactly as the original does for what it keeps. Standard library only.
"""
import struct
import sys


def records(buf, pos):
    while pos + 3 <= len(buf):
        size, kind = struct.unpack_from("<HB", buf, pos)
        end = pos + 3 + size
        if end > len(buf):
            raise SystemExit(f"truncated record at byte {pos}")
        yield pos, end, chr(kind), buf[pos + 3:end]
        pos = end


def main():
    src, dst, t0, t1, *topics = sys.argv[1:]
    t0_us, t1_us = float(t0) * 1e6, float(t1) * 1e6
    buf = open(src, "rb").read()
    assert buf[:7] == b"ULog\x01\x12\x35", "not a ULog"
    out = bytearray(buf[:16])
    keep_ids = set()
    kept = {}
    for pos, end, kind, payload in records(buf, 16):
        if kind == "B":
            # flag bits: refuse logs with appended data (their offsets would break)
            appended = struct.unpack_from("<3Q", payload, 16)
            assert appended == (0, 0, 0), "appended data offsets not supported"
            out += buf[pos:end]
        elif kind in "FIMPQ":
            out += buf[pos:end]
        elif kind == "A":
            multi_id, msg_id = struct.unpack_from("<BH", payload, 0)
            name = payload[3:].decode()
            if name in topics:
                keep_ids.add(msg_id)
            out += buf[pos:end]
        elif kind == "D":
            msg_id, t_us = struct.unpack_from("<HQ", payload, 0)
            if msg_id in keep_ids and t0_us <= t_us <= t1_us:
                out += buf[pos:end]
                kept[msg_id] = kept.get(msg_id, 0) + 1
    open(dst, "wb").write(out)
    print(f"wrote {len(out)} bytes; data records kept per msg_id: {kept}")


if __name__ == "__main__":
    main()
