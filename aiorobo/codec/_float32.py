"""float32 values with their exact bits, signalling NaNs included.

A Python float is a double. The hardware's float32 <-> double conversions (``struct`` 'f')
keep every number exactly but set the quiet bit of a signalling NaN (0x7f800001 comes back
as 0x7fc00001). These functions move a float32 NaN into a double and back by its bits
instead: the sign, the all-ones exponent and the 23 payload bits (as the top of the double's
52), so decoding and re-encoding a scalar float32 sends back the bytes that arrived.
"""

from __future__ import annotations

import struct

__all__ = ["float32_bits", "float32_from_bits"]

_F32 = struct.Struct("<f")
_U32 = struct.Struct("<I")
_F64 = struct.Struct("<d")
_U64 = struct.Struct("<Q")
_EXPONENT32 = 0x7F800000
_PAYLOAD32 = 0x007FFFFF
_QUIET32 = 0x00400000


def float32_from_bits(bits: int) -> float:
    """The float32 with these 32 bits, as a Python float (a NaN keeps its payload bits)."""
    if bits & _EXPONENT32 == _EXPONENT32 and bits & _PAYLOAD32:
        sign = (bits >> 31) << 63
        double = sign | (0x7FF << 52) | ((bits & _PAYLOAD32) << 29)
        value: float = _F64.unpack(_U64.pack(double))[0]
        return value
    number: float = _F32.unpack(_U32.pack(bits))[0]
    return number


def float32_bits(value: float) -> int:
    """The 32 bits of ``value`` as a float32 (a NaN's payload taken from its top bits)."""
    if value != value:
        double: int = _U64.unpack(_F64.pack(value))[0]
        payload = (double >> 29) & _PAYLOAD32
        if not payload:  # payload only in the low bits: not representable, send a quiet NaN
            payload = _QUIET32
        return ((double >> 63) << 31) | _EXPONENT32 | payload
    bits: int = _U32.unpack(_F32.pack(value))[0]
    return bits
