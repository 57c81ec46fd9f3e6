"""The CRCs of the CAN frames' E2E protection (msgs/e2e.h, AUTOSAR Profiles 1 and 2), written once
in Python, independently of the C code, for the tools that check bus logs (robot-bench can-decode)
and build frames (robot-bench gen-fuzz-corpus). Standard library only.

Profile 2 (the default): CRC-8H2F, polynomial 0x2F, init 0xFF, xor-out 0xFF, no reflection (check
value of b"123456789": 0xDF), over [data bytes 1..7, DataIDList[counter]], with DataIDList[c] the
id's low byte for every c; counter 0..15.
Profile 1: CRC-8 SAE J1850, polynomial 0x1D, init 0xFF, xor-out 0xFF (check value 0x4B), over
[id low byte, id high byte, data bytes 1..7]; counter 0..14."""


def _crc8(data: bytes, poly: int) -> int:
    crc = 0xFF
    for b in data:
        crc ^= b
        for _ in range(8):
            crc = ((crc << 1) ^ poly) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ 0xFF


def crc8_j1850(data: bytes) -> int:
    return _crc8(data, 0x1D)


def crc8_h2f(data: bytes) -> int:
    return _crc8(data, 0x2F)


def p01_crc(frame_id: int, data: bytes) -> int:
    """Profile 1 CRC byte of a frame with this 11-bit id and data (data[0], the CRC, is skipped)."""
    return crc8_j1850(bytes([frame_id & 0xFF, (frame_id >> 8) & 0xFF]) + bytes(data[1:]))


def p02_crc(frame_id: int, data: bytes) -> int:
    """Profile 2 CRC byte of a frame with this 11-bit id and data (data[0], the CRC, is skipped)."""
    return crc8_h2f(bytes(data[1:]) + bytes([frame_id & 0xFF]))


COUNTER_MOD = {1: 15, 2: 16}
CRC = {1: p01_crc, 2: p02_crc}
DEFAULT_PROFILE = 2
