"""Node parameters, ROS 2 style: typed values, descriptors with ranges, validation, change
events as async iterators, and pydantic models as groups of parameters.

``ParameterStore`` is what ``node.declare_parameter(...)`` and the parameter services use.
"""

from __future__ import annotations

from aiorobo.params._descriptor import (
    FloatingPointRange as FloatingPointRange,
)
from aiorobo.params._descriptor import (
    IntegerRange as IntegerRange,
)
from aiorobo.params._descriptor import (
    ParameterDescriptor as ParameterDescriptor,
)
from aiorobo.params._descriptor import (
    SetResult as SetResult,
)
from aiorobo.params._events import (
    ParameterEvent as ParameterEvent,
)
from aiorobo.params._events import (
    ParameterEventStream as ParameterEventStream,
)
from aiorobo.params._store import (
    ParameterList as ParameterList,
)
from aiorobo.params._store import (
    ParameterStore as ParameterStore,
)
from aiorobo.params._store import (
    Validator as Validator,
)
from aiorobo.params._values import (
    ParameterType as ParameterType,
)
from aiorobo.params._values import (
    normalize_value as normalize_value,
)
from aiorobo.params._values import (
    validate_parameter_name as validate_parameter_name,
)

__all__ = [
    "FloatingPointRange",
    "IntegerRange",
    "ParameterDescriptor",
    "ParameterEvent",
    "ParameterEventStream",
    "ParameterList",
    "ParameterStore",
    "ParameterType",
    "SetResult",
    "Validator",
    "normalize_value",
    "validate_parameter_name",
]
