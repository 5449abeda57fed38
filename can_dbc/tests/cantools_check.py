#!/usr/bin/env python3
"""Cross-checks our DBC codec against cantools, a decoder no one here wrote.

1. Loads the DBC strictly; any warning fails.
2. Decodes a candump log (ours, or one written by `sil run --candump`) with cantools and
   compares every signal of every frame with our decoder's values (within half an LSB).
3. Encodes a set of messages with cantools from the values our encoder used, and compares
   the bytes with ours.
4. Encodes random in-range messages with cantools, has our decoder read them back, and
   compares values (half an LSB) and our re-encoded bytes with cantools' bytes.
5. Compares every value table (VAL_) our generated code carries, the enums of valid values
   and the special values (OutOfRange, Unavailable) alike, with cantools' choices, and has
   cantools name the special raw values of the log's frames as our tables do.

usage: cantools_check.py DBC LOG DECODER
  DECODER is the `crossing` example binary (it decodes logs and writes the encode set).
"""

import json
import logging
import math
import os
import random
import subprocess
import sys
import tempfile
import warnings

import cantools
from cantools.logreader import Parser


class Failures:
    def __init__(self):
        self.items = []

    def add(self, msg):
        if len(self.items) < 20:
            print("MISMATCH:", msg)
        self.items.append(msg)


def load_dbc_strictly(path):
    """Loads the DBC with strict checks; a Python warning or a logged warning is an error."""
    records = []

    class Collect(logging.Handler):
        def emit(self, record):
            records.append(record)

    handler = Collect(level=logging.WARNING)
    logging.getLogger("cantools").addHandler(handler)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        db = cantools.database.load_file(path, strict=True)
    logging.getLogger("cantools").removeHandler(handler)
    if records:
        sys.exit("cantools warned while loading the DBC: %s" % [r.getMessage() for r in records])
    return db


def run_decoder(decoder, *args):
    subprocess.run([decoder, *args], check=True)


def decode_ours(decoder, log, tmp, name):
    out = os.path.join(tmp, name)
    run_decoder(decoder, "--decode", log, "--json", out)
    with open(out) as f:
        return json.load(f)


def lsb(db_msg, sig_name):
    return abs(db_msg.get_signal_by_name(sig_name).scale)


def tolerance(lsb_, value):
    """Half an LSB, the bound of rounding to the nearest raw value, plus the f32 rounding of
    our decoded value (2^-23 relative, twice for the scaling and the printing)."""
    return 0.5 * lsb_ + abs(value) * 2.0 ** -22


def compare_signals(db_msg, theirs, ours, where, fail):
    if set(theirs) != set(ours):
        fail.add("%s: signal sets differ: %s vs %s" % (where, sorted(theirs), sorted(ours)))
        return 0
    for name, value in theirs.items():
        tol = tolerance(lsb(db_msg, name), float(value))
        if abs(float(value) - float(ours[name])) > tol:
            fail.add("%s.%s: cantools %r, ours %r" % (where, name, value, ours[name]))
    return len(theirs)


def check_log(db, log, ours, fail):
    """Step 2: every frame of the log, every signal."""
    frames = signals = 0
    with open(log) as f:
        entries = [e for e in Parser(f) if e is not None]
    if len(entries) != len(ours):
        fail.add("frame counts differ: cantools %d, ours %d" % (len(entries), len(ours)))
    for entry, mine in zip(entries, ours):
        where = "line %d (0x%X)" % (mine["line"], entry.frame_id)
        if "error" in mine:
            fail.add("%s: our decoder rejected it: %s" % (where, mine["error"]))
            continue
        db_msg = db.get_message_by_frame_id(entry.frame_id)
        theirs = db_msg.decode(bytes(entry.data), decode_choices=False, scaling=True)
        signals += compare_signals(db_msg, theirs, mine["signals"], where, fail)
        frames += 1
    return frames, signals


def check_encode_set(db, decoder, tmp, fail):
    """Step 3: cantools encodes the values our encoder used; the bytes must be ours."""
    path = os.path.join(tmp, "encode_set.json")
    run_decoder(decoder, "--encode-set", path)
    with open(path) as f:
        cases = json.load(f)
    for case in cases:
        db_msg = db.get_message_by_frame_id(case["id"])
        # Invalid values lie outside [min, max] by design, so range checks are off here.
        data = db_msg.encode(case["values"], scaling=True, strict=False)
        if data.hex().upper() != case["data"]:
            fail.add("encode %s %s: cantools %s, ours %s"
                     % (case["name"], case["values"], data.hex().upper(), case["data"]))
    return len(cases)


def random_messages(db, rng, per_message):
    """In-range physical values for every signal, as cantools sees the DBC."""
    for msg in db.messages:
        for _ in range(per_message):
            values = {}
            for s in msg.signals:
                lo = math.ceil((s.minimum - s.offset) / s.scale - 1e-9)
                hi = math.floor((s.maximum - s.offset) / s.scale + 1e-9)
                raw = rng.randint(int(lo), int(hi))
                values[s.name] = raw * s.scale + s.offset
            yield msg, values


def check_cantools_encoded(db, decoder, tmp, fail):
    """Step 4: cantools encodes, our decoder reads back values and re-encodes the bytes."""
    rng = random.Random(4)
    log = os.path.join(tmp, "cantools_encoded.log")
    sent = []
    with open(log, "w") as f:
        for i, (msg, values) in enumerate(random_messages(db, rng, 25)):
            data = msg.encode(values, scaling=True, strict=True)
            f.write("(%d.%06d) can0 %03X#%s\n" % (1700000000, i, msg.frame_id, data.hex().upper()))
            sent.append((msg, values, data))
    ours = decode_ours(decoder, log, tmp, "cantools_encoded.json")
    if len(ours) != len(sent):
        fail.add("round trip: %d frames sent, %d decoded" % (len(sent), len(ours)))
    for (msg, values, data), mine in zip(sent, ours):
        where = "cantools-encoded %s" % msg.name
        if "error" in mine:
            fail.add("%s %s: our decoder rejected it: %s" % (where, data.hex(), mine["error"]))
            continue
        compare_signals(msg, values, mine["signals"], where, fail)
        if mine["reencoded"] != data.hex().upper():
            fail.add("%s: cantools %s, ours re-encoded %s" % (where, data.hex().upper(), mine["reencoded"]))
    return len(sent)


def check_tables(db, decoder, tmp, log, fail):
    """Step 5: our value tables against cantools' choices; the log's special values named."""
    path = os.path.join(tmp, "tables.json")
    run_decoder(decoder, "--tables", path)
    with open(path) as f:
        ours = json.load(f)
    tables = {}
    for t in ours:
        db_msg = db.get_message_by_frame_id(t["id"])
        sig = db_msg.get_signal_by_name(t["signal"])
        theirs = {int(k): str(v) for k, v in (sig.choices or {}).items()}
        mine = {int(k): v for k, v in t["choices"]}
        if theirs != mine:
            fail.add("table %s.%s: cantools %s, ours %s" % (db_msg.name, sig.name, theirs, mine))
        tables[(t["id"], t["signal"])] = mine
    for msg in db.messages:
        for sig in msg.signals:
            if sig.choices and (msg.frame_id, sig.name) not in tables:
                fail.add("table %s.%s: cantools has it, our code does not" % (msg.name, sig.name))
    named = 0
    with open(log) as f:
        entries = [e for e in Parser(f) if e is not None]
    for entry in entries:
        db_msg = db.get_message_by_frame_id(entry.frame_id)
        theirs = db_msg.decode(bytes(entry.data), decode_choices=True, scaling=True)
        for name, value in theirs.items():
            table = tables.get((entry.frame_id, name))
            if table is None:
                continue
            raw = db_msg.get_signal_by_name(name)
            if isinstance(value, (int, float)):
                # cantools gave a number: our table must not name its raw value.
                code = round((float(value) - raw.offset) / raw.scale)
                if code in table:
                    fail.add("0x%X %s: raw %d is %s in our table, a number to cantools"
                             % (entry.frame_id, name, code, table[code]))
            else:
                named += 1
                if str(value) not in table.values():
                    fail.add("0x%X %s: cantools names %s, our table %s" % (entry.frame_id, name, value, table))
    return len(ours), named


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    dbc, log, decoder = sys.argv[1:]
    fail = Failures()
    db = load_dbc_strictly(dbc)
    print("cantools %s loaded %s strictly: %d messages, no warnings"
          % (cantools.__version__, os.path.basename(dbc), len(db.messages)))
    with tempfile.TemporaryDirectory() as tmp:
        ours = decode_ours(decoder, log, tmp, "log.json")
        frames, signals = check_log(db, log, ours, fail)
        print("decoded %s: %d frames, %d signal values compared" % (os.path.basename(log), frames, signals))
        n = check_encode_set(db, decoder, tmp, fail)
        print("encode set: %d messages, our bytes vs cantools.encode" % n)
        n = check_cantools_encoded(db, decoder, tmp, fail)
        print("cantools-encoded: %d messages decoded and re-encoded by us" % n)
        n, named = check_tables(db, decoder, tmp, log, fail)
        print("value tables: %d compared with cantools' choices; %d named values in the log"
              % (n, named))
    if fail.items:
        sys.exit("cantools cross-check FAILED: %d mismatches" % len(fail.items))
    print("cantools cross-check passed")


if __name__ == "__main__":
    main()
