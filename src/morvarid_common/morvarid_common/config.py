"""Declare ROS parameters from a frozen dataclass and build the config from them.

Design notes: ``docs/design/common.md``, section ``morvarid_common.config``.
"""

from __future__ import annotations

import dataclasses
import typing
from typing import Any, TypeVar

T = TypeVar("T")


def param(default: Any, doc: str, **kwargs: Any) -> Any:
    """A dataclass field with a default and a description for the ROS parameter."""
    if isinstance(default, list):
        value = list(default)
        return dataclasses.field(
            default_factory=lambda: list(value), metadata={"doc": doc, **kwargs}
        )
    return dataclasses.field(default=default, metadata={"doc": doc, **kwargs})


def _ros_type(annotation: Any):
    from rcl_interfaces.msg import ParameterType

    origin = typing.get_origin(annotation)
    if origin in (list, tuple):
        (arg, *_) = typing.get_args(annotation) or (str,)
        return {
            float: ParameterType.PARAMETER_DOUBLE_ARRAY,
            int: ParameterType.PARAMETER_INTEGER_ARRAY,
            bool: ParameterType.PARAMETER_BOOL_ARRAY,
            str: ParameterType.PARAMETER_STRING_ARRAY,
        }[arg]
    return {
        float: ParameterType.PARAMETER_DOUBLE,
        int: ParameterType.PARAMETER_INTEGER,
        bool: ParameterType.PARAMETER_BOOL,
        str: ParameterType.PARAMETER_STRING,
    }[annotation]


def _coerce(annotation: Any, value: Any) -> Any:
    origin = typing.get_origin(annotation)
    if origin in (list, tuple):
        (arg, *_) = typing.get_args(annotation) or (str,)
        items = [arg(v) for v in (value or [])]
        return tuple(items) if origin is tuple else items
    if annotation is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise TypeError(f"expected a number, got {value!r}")
        return float(value)
    return value


def declare_config(node, cls: type[T], prefix: str = "") -> T:
    """Declare every field of the frozen dataclass ``cls`` on ``node`` and build it.

    Raises ValueError (with the parameter name) when a value has the wrong type or the
    dataclass's ``validate()`` refuses it: the node then fails at start with a clear
    message instead of running with a bad configuration.
    """
    from rcl_interfaces.msg import ParameterDescriptor

    hints = typing.get_type_hints(cls)
    values: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        name = prefix + f.name
        annotation = hints[f.name]
        if f.default is not dataclasses.MISSING:
            default = f.default
        elif f.default_factory is not dataclasses.MISSING:  # type: ignore[misc]
            default = f.default_factory()  # type: ignore[misc]
        else:
            raise TypeError(f"config field {f.name} needs a default")
        if isinstance(default, tuple):
            default = list(default)
        # Floats are declared with dynamic typing so that "rate: 5" in a YAML file (an
        # integer to the parser) is accepted; _coerce then checks the value is numeric.
        descriptor = ParameterDescriptor(
            name=name,
            type=_ros_type(annotation),
            description=f.metadata.get("doc", ""),
            dynamic_typing=annotation is float,
        )
        if node.has_parameter(name):
            value = node.get_parameter(name).value
        else:
            # An empty list says nothing of its element type (rclpy would infer a byte
            # array): declare such a parameter by its type; unset reads back as None.
            declared = default
            if isinstance(default, list) and not default:
                from rclpy.parameter import Parameter

                declared = Parameter.Type(descriptor.type)
            try:
                value = node.declare_parameter(name, declared, descriptor).value
            except Exception as exc:  # InvalidParameterTypeException and friends
                raise ValueError(f"parameter {name!r}: {exc}") from exc
        try:
            values[f.name] = _coerce(annotation, value)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"parameter {name!r}: {exc}") from exc
    cfg = cls(**values)
    validate = getattr(cfg, "validate", None)
    if callable(validate):
        validate()
    return cfg
