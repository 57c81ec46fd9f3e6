"""The CAN tag of the authenticated CAN FD frames (msgs/can_fd_codec.h, docs/wire.md
"Authentication (CAN FD)"), written from its definition in Python for the tools that build or
check such frames (the attack bus of tests/integration/slcan_bus.py, robot-bench bench's check of
the board's SipHash): the key derivation and SipHash-2-4 are libsodium's (through ctypes), the
rest is this file.

    key file: 32 bytes (64 hex digits); the CAN SipHash key = BLAKE2b-128 keyed with them of the
              label b"robot-bench can siphash24 key" (libsodium crypto_generichash)
    tag:      the first TAG_BYTES bytes of SipHash-2-4 of
              id (2 bytes LE) | len (1) | data[0 .. len - TAG_BYTES) | FV (4 bytes LE)
"""
import ctypes
import ctypes.util
import hashlib

TAG_BYTES = 6  # CAN_FD_TAG_LEN
CAN_KEY_LABEL = b"robot-bench can siphash24 key"


def siphash24(msg, key):
    """libsodium's crypto_shorthash (SipHash-2-4) of msg under the 16-byte key: 8 bytes."""
    so = ctypes.CDLL(ctypes.util.find_library("sodium") or "libsodium.so.23")
    out = ctypes.create_string_buffer(8)
    so.crypto_shorthash(out, msg, ctypes.c_ulonglong(len(msg)), key)
    return out.raw


def read_key_file(path):
    """The 32-byte key of a key file (64 hex digits on one line, or 32 raw bytes)."""
    raw = open(path, "rb").read()
    return raw if len(raw) == 32 else bytes.fromhex(raw.decode().strip())


def can_sip_key(file_key):
    """The CAN tag's SipHash key from the file's 32 bytes (crypto_generichash: keyed BLAKE2b)."""
    return hashlib.blake2b(CAN_KEY_LABEL, key=file_key, digest_size=16).digest()


def can_tag(sip_key, frame_id, data, fv):
    """The tag of a frame of len(data) bytes (its last TAG_BYTES ignored) for freshness fv."""
    n = len(data) - TAG_BYTES
    msg = (bytes([frame_id & 0xFF, (frame_id >> 8) & 0x07, len(data)]) + bytes(data[:n]) +
           (fv & 0xFFFFFFFF).to_bytes(4, "little"))
    return siphash24(msg, sip_key)[:TAG_BYTES]
