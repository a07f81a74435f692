# SPDX-License-Identifier: BSD-3-Clause
"""Reference encoder/decoder of haptic-mcl's live wire protocol, version 1.

The protocol is described in doc/protocol.md; the byte layout is the comment of
libs/hwdrivers/include/hmcl/hwdrivers/protocol.h. Python 3.11 standard library only.

Module API:
    encode(msg: dict) -> bytes       a message dict (keys of the description line) to a datagram
    decode(data: bytes) -> dict      a datagram to a message dict; raises DecodeError
    describe(msg: dict) -> str       a message dict to its description line
    parse_description(line) -> dict  a description line to a message dict; raises ValueError
    crc32(data, crc=0) -> int        the protocol's CRC-32 (zlib's)

Command line:
    python3 doc/hmcl_protocol.py encode DESC.txt OUTDIR   one datagram per description line
    python3 doc/hmcl_protocol.py decode INDIR OUT.txt     one line per INDIR/*.bin
    python3 doc/hmcl_protocol.py selftest                 round trips and every decode error
"""

import argparse
import math
import os
import random
import struct
import sys
import zlib

MAGIC = b"HMCL"
VERSION = 1
HEADER_SIZE = 32
TYPES = {"STATE": 1, "MOCAP": 2, "POSE": 3}
TYPE_NAMES = {v: k for k, v in TYPES.items()}
PAYLOAD_SIZE = {"STATE": 404, "MOCAP": 56, "POSE": 256}
MAX_DATAGRAM = HEADER_SIZE + PAYLOAD_SIZE["STATE"]
CONTACT_VALUES = (0, 1, 2, 255)  # none, standing, probe, unknown
QUAT_NORM_TOL = 1e-3

#: Decode errors in the order the decoder checks.
ERROR_NAMES = ("bad_magic", "truncated", "bad_version", "bad_type", "bad_length",
               "oversized", "bad_crc", "bad_value")

# Header: magic, version, type, reserved u16, stream, seq, stamp, payload length, CRC.
_HEADER = struct.Struct("<4sBBHIIqII")
_CRC_OFFSET = 28
# Payloads (reserved bytes as pad bytes 'x': written as 0, ignored when read).
_FOOT_FMT = "3fBB2xf6f"  # position, contact, ft_valid, reserved, normal force, F/T
_STATE = struct.Struct("<7dB3x21d" + _FOOT_FMT * 4)
_MOCAP = struct.Struct("<7d")
_POSE = struct.Struct("<IIq7d21dff8x")
assert _HEADER.size == HEADER_SIZE
assert struct.calcsize("<" + _FOOT_FMT) == 44
assert (_STATE.size, _MOCAP.size, _POSE.size) == (404, 56, 256)

# --- the message keys, in description-line order -----------------------------------------
# Kinds: u8, u32, i64 (integers), bool (0|1), f64, f32.
_COMMON = [("stream", "u32"), ("seq", "u32"), ("stamp", "i64")]
_POSE7 = [(k, "f64") for k in ("x", "y", "z", "qw", "qx", "qy", "qz")]
_COV = [("c%d" % i, "f64") for i in range(21)]


def _foot_keys(i):
    p = "f%d_" % i
    return ([(p + "px", "f32"), (p + "py", "f32"), (p + "pz", "f32"),
             (p + "contact", "u8"), (p + "ftv", "bool"), (p + "fn", "f32")] +
            [(p + "ft%d" % j, "f32") for j in range(6)])


KEYS = {
    "STATE": _COMMON + _POSE7 + [("has_cov", "bool")] + _COV +
             [kv for i in range(4) for kv in _foot_keys(i)],
    "MOCAP": _COMMON + _POSE7,
    "POSE": _COMMON + [("step", "u32"), ("flags", "u32"), ("td_stamp", "i64")] + _POSE7 +
            _COV + [("std_xy", "f32"), ("ess", "f32")],
}
_KIND = {t: dict(keys) for t, keys in KEYS.items()}
MAX_STAMP = 1 << 62  # stamps (and their differences) fit in an i64
_INT_RANGE = {"u8": (0, 0xFF), "u32": (0, 0xFFFFFFFF), "i64": (-(1 << 63), (1 << 63) - 1),
              "bool": (0, 1)}


class DecodeError(Exception):
    """A malformed datagram; .name is one of ERROR_NAMES, .detail says why."""

    def __init__(self, name, detail=""):
        assert name in ERROR_NAMES, name
        super().__init__("%s: %s" % (name, detail) if detail else name)
        self.name = name
        self.detail = detail


def crc32(data, crc=0):
    """CRC-32/ISO-HDLC (zlib's crc32); crc32(b"123456789") == 0xCBF43926."""
    return zlib.crc32(data, crc) & 0xFFFFFFFF


def _f32(v):
    """v rounded to float32, as a Python float."""
    return struct.unpack("<f", struct.pack("<f", v))[0]


def _check_msg(msg):
    """The message type of a dict with exactly the keys of its type, ints in range."""
    if not isinstance(msg, dict):
        raise ValueError("message: not a dict")
    t = msg.get("type")
    if t not in KEYS:
        raise ValueError("message: key 'type': %r is not STATE, MOCAP or POSE" % (t,))
    kinds = _KIND[t]
    for k in msg:
        if k != "type" and k not in kinds:
            raise ValueError("message: unknown key %r for type %s" % (k, t))
    for k, kind in KEYS[t]:
        if k not in msg:
            raise ValueError("message: missing key %r" % k)
        v = msg[k]
        if kind in _INT_RANGE:
            lo, hi = _INT_RANGE[kind]
            if not isinstance(v, int) or not lo <= v <= hi:
                raise ValueError("message: key %r: %r is not an integer in [%d, %d]"
                                 % (k, v, lo, hi))
        elif not isinstance(v, (int, float)) or isinstance(v, bool):
            raise ValueError("message: key %r: %r is not a number" % (k, v))
    return t


def encode(msg):
    """The datagram (header, payload, CRC) of a message dict.

    Values are not checked for finiteness or unit quaternions (so that bad datagrams can be
    built on purpose); float32 fields are rounded to float32."""
    t = _check_msg(msg)
    g = msg.__getitem__
    pose = [float(g(k)) for k, _ in _POSE7]
    cov = [float(g(k)) for k, _ in _COV] if t != "MOCAP" else []
    try:
        if t == "STATE":
            vals = pose + [int(g("has_cov"))] + cov
            for i in range(4):
                p = "f%d_" % i
                vals += [float(g(p + "px")), float(g(p + "py")), float(g(p + "pz")),
                         int(g(p + "contact")), int(g(p + "ftv")), float(g(p + "fn"))]
                vals += [float(g(p + "ft%d" % j)) for j in range(6)]
            payload = _STATE.pack(*vals)
        elif t == "MOCAP":
            payload = _MOCAP.pack(*pose)
        else:
            payload = _POSE.pack(g("step"), g("flags"), g("td_stamp"), *pose, *cov,
                                 float(g("std_xy")), float(g("ess")))
    except OverflowError as e:
        raise ValueError("message: a float32 field is out of float32 range (%s)" % e) from None
    head = _HEADER.pack(MAGIC, VERSION, TYPES[t], 0, g("stream"), g("seq"), g("stamp"),
                        len(payload), 0)
    crc = crc32(payload, crc32(head[:_CRC_OFFSET]))
    return head[:_CRC_OFFSET] + struct.pack("<I", crc) + payload


def decode(data):
    """The message dict of a datagram; raises DecodeError (checks in the documented order)."""
    data = bytes(data)
    n = len(data)
    if n < 4 or data[:4] != MAGIC:
        raise DecodeError("bad_magic", "not an HMCL datagram")
    if n < HEADER_SIZE:
        raise DecodeError("truncated", "%d bytes, shorter than the header" % n)
    _, version, tcode, _, stream, seq, stamp, length, crc_field = _HEADER.unpack_from(data)
    if version != VERSION:
        raise DecodeError("bad_version", "version %d, expected %d" % (version, VERSION))
    if tcode not in TYPE_NAMES:
        raise DecodeError("bad_type", "type %d" % tcode)
    t = TYPE_NAMES[tcode]
    if length != PAYLOAD_SIZE[t]:
        raise DecodeError("bad_length", "payload length %d, expected %d for %s"
                          % (length, PAYLOAD_SIZE[t], t))
    if n < HEADER_SIZE + length:
        raise DecodeError("truncated", "%d bytes, expected %d" % (n, HEADER_SIZE + length))
    if n > HEADER_SIZE + length:
        raise DecodeError("oversized", "%d bytes, expected %d" % (n, HEADER_SIZE + length))
    payload = data[HEADER_SIZE:]
    if crc32(payload, crc32(data[:_CRC_OFFSET])) != crc_field:
        raise DecodeError("bad_crc", "CRC mismatch")

    msg = {"type": t, "stream": stream, "seq": seq, "stamp": stamp}
    if t == "STATE":
        v = _STATE.unpack(payload)
        msg.update(zip((k for k, _ in _POSE7), v[0:7]))
        msg["has_cov"] = v[7] & 1
        msg.update(zip((k for k, _ in _COV), v[8:29]))
        for i in range(4):
            f = v[29 + 12 * i: 41 + 12 * i]
            p = "f%d_" % i
            if f[3] not in CONTACT_VALUES:
                raise DecodeError("bad_value", "foot %d: contact %d" % (i, f[3]))
            if f[4] not in (0, 1):
                raise DecodeError("bad_value", "foot %d: ft_valid %d" % (i, f[4]))
            msg.update({p + "px": f[0], p + "py": f[1], p + "pz": f[2], p + "contact": f[3],
                        p + "ftv": f[4], p + "fn": f[5]})
            msg.update((p + "ft%d" % j, f[6 + j]) for j in range(6))
    elif t == "MOCAP":
        msg.update(zip((k for k, _ in _POSE7), _MOCAP.unpack(payload)))
    else:
        v = _POSE.unpack(payload)
        msg.update(step=v[0], flags=v[1], td_stamp=v[2])
        msg.update(zip((k for k, _ in _POSE7), v[3:10]))
        msg.update(zip((k for k, _ in _COV), v[10:31]))
        msg.update(std_xy=v[31], ess=v[32])
    for k in ("stamp", "td_stamp"):
        if k in msg and not 0 <= msg[k] < MAX_STAMP:
            raise DecodeError("bad_value", "%s %d ns outside [0, 2^62)" % (k, msg[k]))
    for k, kind in KEYS[t]:
        if kind in ("f64", "f32") and not math.isfinite(msg[k]):
            raise DecodeError("bad_value", "%s is %r" % (k, msg[k]))
    norm = math.sqrt(sum(msg[k] * msg[k] for k in ("qw", "qx", "qy", "qz")))  # no OverflowError
    if abs(norm - 1.0) > QUAT_NORM_TOL:
        raise DecodeError("bad_value", "quaternion norm %.9g is not 1" % norm)
    return msg


# --- description lines --------------------------------------------------------------------
def describe(msg):
    """The description line of a message dict (floats as hex floats)."""
    t = _check_msg(msg)
    out = ["type=" + t]
    for k, kind in KEYS[t]:
        v = msg[k]
        if kind == "f64":
            out.append("%s=%s" % (k, float.hex(float(v))))
        elif kind == "f32":
            out.append("%s=%s" % (k, float.hex(_f32(float(v)))))
        else:
            out.append("%s=%d" % (k, v))
    return " ".join(out)


def _parse_int(key, s, kind):
    digits = s[1:] if s[:1] in ("-", "+") else s
    if not digits or any(c not in "0123456789" for c in digits):
        raise ValueError("description: key %r: %r is not a decimal integer" % (key, s))
    v = int(s)
    lo, hi = _INT_RANGE[kind]
    if not lo <= v <= hi:
        raise ValueError("description: key %r: %s is out of [%d, %d]" % (key, s, lo, hi))
    return v


def _parse_float(key, s, kind):
    body = s[1:] if s[:1] in ("-", "+") else s
    try:
        if body.lower() in ("inf", "infinity", "nan"):
            v = float(s)
        elif body[:2] in ("0x", "0X") and "_" not in body:
            v = float.fromhex(s)
        else:
            raise ValueError
    except (ValueError, OverflowError):
        raise ValueError("description: key %r: %r is not a hex float (like 0x1.8p+1)"
                         % (key, s)) from None
    if kind == "f32" and math.isfinite(v):
        try:
            exact = _f32(v) == v
        except OverflowError:
            exact = False
        if not exact:
            raise ValueError("description: key %r: %s is not a float32 value" % (key, s))
    return v


def parse_description(line):
    """The message dict of a description line; raises ValueError naming the key."""
    kv = {}
    for tok in line.split():
        k, eq, v = tok.partition("=")
        if not eq or not k:
            raise ValueError("description: %r is not key=value" % tok)
        if k in kv:
            raise ValueError("description: key %r given twice" % k)
        kv[k] = v
    if "type" not in kv:
        raise ValueError("description: missing key 'type'")
    t = kv.pop("type")
    if t not in KEYS:
        raise ValueError("description: key 'type': %r is not STATE, MOCAP or POSE" % t)
    for k in kv:
        if k not in _KIND[t]:
            raise ValueError("description: unknown key %r for type %s" % (k, t))
    msg = {"type": t}
    for k, kind in KEYS[t]:
        if k not in kv:
            raise ValueError("description: missing key %r" % k)
        if kind in _INT_RANGE:
            msg[k] = _parse_int(k, kv[k], kind)
        else:
            msg[k] = _parse_float(k, kv[k], kind)
    return msg


def decode_line(data):
    """The description line of a datagram, or 'error=<name>'."""
    try:
        return describe(decode(data))
    except DecodeError as e:
        return "error=" + e.name


# --- self test ----------------------------------------------------------------------------
def _random_double(rng):
    r = rng.random()
    if r < 0.1:
        return rng.choice([0.0, -0.0, 1.0, -1.0, 5e-324, -2.2250738585072014e-308,
                           1.7976931348623157e308])
    if r < 0.4:  # any finite bit pattern
        while True:
            v = struct.unpack("<d", rng.getrandbits(64).to_bytes(8, "little"))[0]
            if math.isfinite(v):
                return v
    return rng.uniform(-100.0, 100.0)


def _random_float32(rng):
    r = rng.random()
    if r < 0.1:
        return rng.choice([0.0, -0.0, 1.0, 2.0 ** -149, -3.4028234663852886e38])
    if r < 0.4:
        while True:
            v = struct.unpack("<f", rng.getrandbits(32).to_bytes(4, "little"))[0]
            if math.isfinite(v):
                return v
    return _f32(rng.uniform(-1000.0, 1000.0))


def random_message(rng, t=None):
    """A valid random message dict (of type t, or of a random type)."""
    t = t or rng.choice(list(KEYS))
    msg = {"type": t}
    for k, kind in KEYS[t]:
        if kind == "u8":
            msg[k] = rng.choice(CONTACT_VALUES)
        elif kind == "i64":  # stamps: valid in [0, 2^62)
            msg[k] = rng.choice([0, MAX_STAMP - 1, rng.randint(0, MAX_STAMP - 1)])
        elif kind in _INT_RANGE:
            lo, hi = _INT_RANGE[kind]
            msg[k] = rng.choice([lo, hi, rng.randint(lo, hi)])
        elif kind == "f64":
            msg[k] = _random_double(rng)
        else:
            msg[k] = _random_float32(rng)
    q = [rng.gauss(0.0, 1.0) for _ in range(4)]
    norm = math.sqrt(sum(c * c for c in q))
    msg.update(zip(("qw", "qx", "qy", "qz"), (c / norm for c in q)))
    return msg


def _reseal(data):
    """data with its CRC field recomputed (data must hold a whole header)."""
    b = bytearray(data)
    crc = crc32(bytes(b[HEADER_SIZE:]), crc32(bytes(b[:_CRC_OFFSET])))
    struct.pack_into("<I", b, _CRC_OFFSET, crc)
    return bytes(b)


def _patched(data, offset, fmt, value, reseal=True):
    b = bytearray(data)
    struct.pack_into("<" + fmt, b, offset, value)
    return _reseal(b) if reseal else bytes(b)


def _corruptions(msg, rng):
    """(label, datagram, expected error name) for every way a datagram can be malformed."""
    good = encode(msg)
    t = msg["type"]
    n = len(good)
    out = [
        ("empty", b"", "bad_magic"),
        ("3 bytes", good[:3], "bad_magic"),
        ("wrong magic", b"HMCX" + good[4:], "bad_magic"),
        ("lower-case magic", b"hmcl" + good[4:], "bad_magic"),
        ("magic only", good[:4], "truncated"),
        ("31 bytes", good[:31], "truncated"),
        ("31 bytes, bad version", _patched(good, 4, "B", 2, False)[:31], "truncated"),
        ("version 0", _patched(good, 4, "B", 0), "bad_version"),
        ("version 2", _patched(good, 4, "B", 2), "bad_version"),
        ("version 2, type 9", _patched(_patched(good, 4, "B", 2), 5, "B", 9), "bad_version"),
        ("type 0", _patched(good, 5, "B", 0), "bad_type"),
        ("type 4", _patched(good, 5, "B", 4), "bad_type"),
        ("type 255, length 0", _patched(_patched(good, 5, "B", 255), 24, "I", 0), "bad_type"),
        ("header only", good[:32], "truncated"),
        ("payload cut by 1", good[:-1], "truncated"),
        ("1 byte appended", good + b"\0", "oversized"),
        ("to 436 + 1 bytes", good + bytes(MAX_DATAGRAM + 1 - n), "oversized"),
        ("CRC field + 1", _patched(good, 28, "I", (crc32(good[HEADER_SIZE:],
                                                           crc32(good[:28])) + 1) & 0xFFFFFFFF,
                                    False), "bad_crc"),
        ("reserved header bytes set, CRC kept", _patched(good, 6, "H", 0xBEEF, False),
         "bad_crc"),
        ("stamp changed, CRC kept", _patched(good, 16, "q", msg["stamp"] ^ 1, False),
         "bad_crc"),
        ("bad value, CRC kept", _patched(good, HEADER_SIZE + 24, "d", math.nan, False),
         "bad_crc"),
    ]
    for length in (0, 1, 56, 256, 404, 436, 0xFFFFFFFF):
        if length != PAYLOAD_SIZE[t]:
            out.append(("length %d" % length, _patched(good, 24, "I", length), "bad_length"))
            out.append(("length %d, cut" % length, _patched(good, 24, "I", length)[:40],
                        "bad_length"))
    for cut in sorted(rng.sample(range(33, n), 5)):
        out.append(("cut to %d bytes" % cut, good[:cut], "truncated"))
    for i in sorted(rng.sample(range(n), 8)):
        if 4 <= i < 6 or 24 <= i < 28:
            continue
        b = bytearray(good)
        b[i] ^= 1 << rng.randrange(8)
        if i < 4:
            out.append(("bit flip at %d" % i, bytes(b), "bad_magic"))
        elif 28 <= i < 32:
            out.append(("CRC bit flip at %d" % i, bytes(b), "bad_crc"))
        else:
            out.append(("bit flip at %d" % i, bytes(b), "bad_crc"))
    # Values: every float field NaN and +-inf, built through encode (which does not check).
    for k, kind in KEYS[t]:
        if kind in ("f64", "f32"):
            for v in (math.nan, math.inf, -math.inf):
                out.append(("%s = %r" % (k, v), encode(dict(msg, **{k: v})), "bad_value"))
    scale_bad = dict(msg, **{k: msg[k] * (1 + 1.5e-3) for k in ("qw", "qx", "qy", "qz")})
    scale_low = dict(msg, **{k: msg[k] * (1 - 1.5e-3) for k in ("qw", "qx", "qy", "qz")})
    zero_q = dict(msg, qw=0.0, qx=0.0, qy=0.0, qz=0.0)
    out += [("quaternion norm 1.0015", encode(scale_bad), "bad_value"),
            ("quaternion norm 0.9985", encode(scale_low), "bad_value"),
            ("zero quaternion", encode(zero_q), "bad_value"),
            ("quaternion qw = 1e300", encode(dict(msg, qw=1e300)), "bad_value")]
    if t == "STATE":
        for i in range(4):
            base = HEADER_SIZE + 228 + 44 * i
            for c in (3, 4, 100, 254):
                out.append(("foot %d contact %d" % (i, c), _patched(good, base + 12, "B", c),
                            "bad_value"))
            for v in (2, 255):
                out.append(("foot %d ft_valid %d" % (i, v), _patched(good, base + 13, "B", v),
                            "bad_value"))
    return out


def _accepted_variants(msg):
    """(label, datagram, message) that must decode: reserved bytes set, norm within 1e-3."""
    good = encode(msg)
    t = msg["type"]
    out = [("reserved header bytes set", _patched(good, 6, "H", 0xFFFF), msg)]
    if t == "STATE":
        b = bytearray(good)
        b[HEADER_SIZE + 57: HEADER_SIZE + 60] = b"\xff\xff\xff"
        for i in range(4):
            base = HEADER_SIZE + 228 + 44 * i
            b[base + 14: base + 16] = b"\xff\xff"
        out.append(("STATE reserved bytes set", _reseal(b), msg))
        flags = _patched(good, HEADER_SIZE + 56, "B", 0xFE | msg["has_cov"])
        out.append(("STATE flags bits 1..7 set", flags, msg))
    if t == "POSE":
        b = bytearray(good)
        b[HEADER_SIZE + 248:] = b"\xff" * 8
        out.append(("POSE reserved bytes set", _reseal(b), msg))
    near = dict(msg, **{k: msg[k] * (1 + 0.9e-3) for k in ("qw", "qx", "qy", "qz")})
    out.append(("quaternion norm 1.0009", encode(near), near))
    return out


def _description_errors(msg, rng):
    """(label, line, word the message must contain) for bad description lines."""
    line = describe(msg)
    toks = line.split()
    k_float = next(k for k, kind in KEYS[msg["type"]] if kind == "f64")
    drop = rng.choice(toks[1:]).partition("=")[0]
    out = [
        ("missing key", " ".join(t for t in toks if not t.startswith(drop + "=")), drop),
        ("missing type", " ".join(toks[1:]), "type"),
        ("unknown key", line + " bogus=1", "bogus"),
        ("duplicate key", line + " seq=1", "seq"),
        ("not key=value", line + " junk", "junk"),
        ("bad type", line.replace("type=" + msg["type"], "type=STATUS"), "type"),
        ("error line", "error=bad_crc", "type"),
        ("decimal float", _replace_value(line, k_float, "1.5"), k_float),
        ("bad hex float", _replace_value(line, k_float, "0x1.8q+1"), k_float),
        ("empty value", _replace_value(line, k_float, ""), k_float),
        ("seq 2^32", _replace_value(line, "seq", "4294967296"), "seq"),
        ("stream -1", _replace_value(line, "stream", "-1"), "stream"),
        ("stamp 2^63", _replace_value(line, "stamp", str(1 << 63)), "stamp"),
        ("stamp 1e3", _replace_value(line, "stamp", "1e3"), "stamp"),
        ("seq 1_0", _replace_value(line, "seq", "1_0"), "seq"),
    ]
    if msg["type"] == "STATE":
        out += [("has_cov 2", _replace_value(line, "has_cov", "2"), "has_cov"),
                ("ftv 2", _replace_value(line, "f1_ftv", "2"), "f1_ftv"),
                ("contact 256", _replace_value(line, "f2_contact", "256"), "f2_contact"),
                ("f32 not exact", _replace_value(line, "f3_fn", "0x1.0000001p+0"), "f3_fn"),
                ("f32 overflow", _replace_value(line, "f0_px", "0x1p+200"), "f0_px")]
    if msg["type"] == "POSE":
        out += [("f32 not exact", _replace_value(line, "ess", "0x1.0000000000001p-1"), "ess")]
    return out


def _replace_value(line, key, value):
    return " ".join(("%s=%s" % (key, value)) if t.partition("=")[0] == key else t
                    for t in line.split())


def _same(a, b):
    """Equal dicts, comparing floats by bit pattern (-0.0 != 0.0, NaN == NaN)."""
    if a.keys() != b.keys():
        return False
    for k in a:
        x, y = a[k], b[k]
        if isinstance(x, float) or isinstance(y, float):
            if struct.pack("<d", float(x)) != struct.pack("<d", float(y)):
                return False
        elif x != y or type(x) is not type(y):
            return False
    return True


def selftest(seed=20240501, count=300, verbose=False):
    """Round trips and corruptions; returns the number of failures (prints a summary)."""
    rng = random.Random(seed)
    failures = []
    counts = {"round trips": 0, "rejected datagrams": 0, "accepted variants": 0,
              "bad description lines": 0, "error names": {}}

    def fail(what):
        failures.append(what)
        if verbose or len(failures) <= 20:
            print("FAIL: " + what, file=sys.stderr)

    if crc32(b"123456789") != 0xCBF43926:
        fail("crc32 check value")
    for i in range(count):
        t = list(KEYS)[i % 3]
        msg = random_message(rng, t)
        data = encode(msg)
        if len(data) != HEADER_SIZE + PAYLOAD_SIZE[t]:
            fail("%s: %d bytes" % (t, len(data)))
        try:
            back = decode(data)
        except DecodeError as e:
            fail("%s seed %d message %d: valid message refused: %s" % (t, seed, i, e))
            continue
        if not _same(back, msg):
            fail("%s message %d: decode(encode(m)) != m" % (t, i))
        if encode(back) != data:
            fail("%s message %d: encode(decode(d)) != d" % (t, i))
        line = describe(msg)
        if not _same(parse_description(line), msg):
            fail("%s message %d: parse(describe(m)) != m" % (t, i))
        toks = line.split()
        rng.shuffle(toks)
        if not _same(parse_description("\t".join(toks)), msg):
            fail("%s message %d: shuffled keys parse differently" % (t, i))
        if decode_line(data) != line:
            fail("%s message %d: decode_line != describe" % (t, i))
        counts["round trips"] += 1

        for label, bad, expected in _corruptions(msg, rng):
            try:
                decode(bad)
                got = "none"
            except DecodeError as e:
                got = e.name
            if got != expected:
                fail("%s message %d, %s: %s, expected %s" % (t, i, label, got, expected))
            counts["rejected datagrams"] += 1
            counts["error names"][expected] = counts["error names"].get(expected, 0) + 1
        for label, variant, expected_msg in _accepted_variants(msg):
            try:
                if not _same(decode(variant), expected_msg):
                    fail("%s message %d, %s: decodes to another message" % (t, i, label))
            except DecodeError as e:
                fail("%s message %d, %s: refused: %s" % (t, i, label, e))
            counts["accepted variants"] += 1
        for label, bad_line, word in _description_errors(msg, rng):
            try:
                parse_description(bad_line)
                fail("%s message %d, description %s: accepted" % (t, i, label))
            except ValueError as e:
                if repr(word) not in str(e):
                    fail("%s message %d, description %s: message %r does not name %r"
                         % (t, i, label, str(e), word))
            counts["bad description lines"] += 1

    names = counts.pop("error names")
    print("hmcl_protocol selftest (seed %d, %d messages)" % (seed, count))
    for k, v in counts.items():
        print("  %-24s %d" % (k, v))
    print("  rejected by name:        " +
          ", ".join("%s %d" % (n, names.get(n, 0)) for n in ERROR_NAMES))
    missing = [n for n in ERROR_NAMES if not names.get(n)]
    if missing:
        fail("error names never exercised: " + ", ".join(missing))
    print("%s: %d failure(s)" % ("FAILED" if failures else "OK", len(failures)))
    return len(failures)


# --- command line -------------------------------------------------------------------------
class _InputError(Exception):
    pass


def _cmd_encode(desc_path, outdir):
    try:
        with open(desc_path, encoding="utf-8") as f:
            lines = f.read().splitlines()
    except (OSError, UnicodeDecodeError) as e:
        raise _InputError("%s: %s" % (desc_path, e)) from None
    datagrams = []
    for lineno, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            datagrams.append(encode(parse_description(line)))
        except ValueError as e:
            raise _InputError("%s:%d: %s" % (desc_path, lineno, e)) from None
    try:
        os.makedirs(outdir, exist_ok=True)
        for i, d in enumerate(datagrams):
            with open(os.path.join(outdir, "%04d.bin" % i), "wb") as f:
                f.write(d)
    except OSError as e:
        raise _InputError("%s: %s" % (outdir, e)) from None
    print("%d datagram(s) written to %s" % (len(datagrams), outdir))


def _cmd_decode(indir, out_path):
    try:
        names = sorted(n for n in os.listdir(indir) if n.endswith(".bin"))
        lines = []
        for n in names:
            with open(os.path.join(indir, n), "rb") as f:
                lines.append(decode_line(f.read()))
    except OSError as e:
        raise _InputError("%s: %s" % (indir, e)) from None
    try:
        with open(out_path, "w", encoding="utf-8") as f:
            f.write("".join(line + "\n" for line in lines))
    except OSError as e:
        raise _InputError("%s: %s" % (out_path, e)) from None
    print("%d datagram(s) decoded to %s" % (len(lines), out_path))


def main(argv=None):
    ap = argparse.ArgumentParser(
        prog="hmcl_protocol.py",
        description="Reference encoder/decoder of haptic-mcl's wire protocol (doc/protocol.md).")
    sub = ap.add_subparsers(dest="cmd", required=True)
    e = sub.add_parser("encode", help="description lines -> OUTDIR/%%04d.bin")
    e.add_argument("desc", metavar="DESC.txt")
    e.add_argument("outdir", metavar="OUTDIR")
    d = sub.add_parser("decode", help="INDIR/*.bin (sorted) -> one line each")
    d.add_argument("indir", metavar="INDIR")
    d.add_argument("out", metavar="OUT.txt")
    s = sub.add_parser("selftest", help="round trips and every decode error")
    s.add_argument("--seed", type=int, default=20240501)
    s.add_argument("--count", type=int, default=300)
    s.add_argument("--verbose", action="store_true")
    args = ap.parse_args(argv)  # exits 2 on bad usage
    try:
        if args.cmd == "encode":
            _cmd_encode(args.desc, args.outdir)
        elif args.cmd == "decode":
            _cmd_decode(args.indir, args.out)
        else:
            if args.count < 1:
                ap.error("--count must be at least 1")
            return 1 if selftest(args.seed, args.count, args.verbose) else 0
    except _InputError as err:
        print("hmcl_protocol.py %s: %s" % (args.cmd, err), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
