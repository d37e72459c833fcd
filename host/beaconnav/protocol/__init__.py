"""The beaconnav wire protocol (generated tables + codecs). See protocol/README.md.

Timing and physics constants (generated too) are in :mod:`beaconnav.protocol.constants`; the
speed of sound from them in :mod:`beaconnav.protocol.sound`.
"""

from beaconnav.protocol._spec import (
    CAN_DEFAULT_BASE_ID,
    FINGERPRINT,
    MESSAGES,
    PROTOCOL_VERSION,
    AckResult,
    LogLevel,
    RangeFlags,
    StatusFlags,
    TimeoutReason,
)
from beaconnav.protocol.codec import (
    ERROR_KINDS,
    MAX_ENCODED_LEN,
    EncodeError,
    Frame,
    FrameError,
    StreamDecoder,
    as_received,
    crc16_ccitt_false,
    decode_frame,
    decode_payload,
    encode_frame,
    encode_payload,
)

__all__ = [
    "CAN_DEFAULT_BASE_ID",
    "ERROR_KINDS",
    "FINGERPRINT",
    "MAX_ENCODED_LEN",
    "MESSAGES",
    "PROTOCOL_VERSION",
    "AckResult",
    "EncodeError",
    "Frame",
    "FrameError",
    "LogLevel",
    "RangeFlags",
    "StatusFlags",
    "StreamDecoder",
    "TimeoutReason",
    "as_received",
    "crc16_ccitt_false",
    "decode_frame",
    "decode_payload",
    "encode_frame",
    "encode_payload",
]
