"""CDR serialization exactly as ROS 2 Jazzy does it (XCDR1 / PLAIN_CDR), compiled per class."""

from __future__ import annotations

from ._api import decoder_source as decoder_source
from ._api import deserialize as deserialize
from ._api import deserializer as deserializer
from ._api import encoder_source as encoder_source
from ._api import serialize as serialize
from ._errors import EncodeError as EncodeError

__all__ = [
    "EncodeError",
    "decoder_source",
    "deserialize",
    "deserializer",
    "encoder_source",
    "serialize",
]
