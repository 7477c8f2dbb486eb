"""Pydantic models declared as groups of parameters."""

from __future__ import annotations

from typing import Literal

import pytest
from pydantic import BaseModel, Field, field_validator

from aiorobo._errors import ParameterError
from aiorobo.params import FloatingPointRange, IntegerRange, ParameterStore, ParameterType


class Motor(BaseModel):
    kp: float = Field(1.0, ge=0, le=10, description="proportional gain")
    ki: float = Field(0.0, gt=-1.0)
    poles: int = Field(4, ge=2, le=24, multiple_of=2)


class Config(BaseModel):
    name: str = "bot"
    enabled: bool = True
    rate: float = 10.0
    ids: list[int] = Field(default_factory=lambda: [1, 2])
    mode: Literal["auto", "manual"] = "auto"
    limit: float | None = None
    blob: bytes = b"\x00"
    motor: Motor = Motor()

    @field_validator("rate")
    @classmethod
    def positive(cls, value: float) -> float:
        if value <= 0:
            raise ValueError("rate must be positive")
        return value


def test_one_parameter_per_field_with_types_and_descriptions() -> None:
    store = ParameterStore("/n")
    config = store.declare_model(Config)
    assert config == Config()
    assert store.names() == [
        "blob",
        "enabled",
        "ids",
        "limit",
        "mode",
        "motor.ki",
        "motor.kp",
        "motor.poles",
        "name",
        "rate",
    ]
    types = {name: store.describe(name).type for name in store.names()}
    assert types == {
        "blob": ParameterType.BYTE_ARRAY,
        "enabled": ParameterType.BOOL,
        "ids": ParameterType.INTEGER_ARRAY,
        "limit": ParameterType.DOUBLE,
        "mode": ParameterType.STRING,
        "motor.ki": ParameterType.DOUBLE,
        "motor.kp": ParameterType.DOUBLE,
        "motor.poles": ParameterType.INTEGER,
        "name": ParameterType.STRING,
        "rate": ParameterType.DOUBLE,
    }
    kp = store.describe("motor.kp")
    assert kp.description == "proportional gain"
    assert kp.floating_point_range == FloatingPointRange(0.0, 10.0)
    assert kp.additional_constraints == ">= 0, <= 10"
    assert store.describe("motor.poles").integer_range == IntegerRange(2, 24, 2)
    assert store.describe("motor.ki").floating_point_range is None
    assert store.describe("motor.ki").additional_constraints == "> -1.0"
    assert store.describe("mode").additional_constraints == "one of 'auto', 'manual'"
    assert store.get_or("limit") is None


def test_overrides_and_prefixes_apply() -> None:
    store = ParameterStore("/n", {"cfg.motor.kp": 2, "cfg.name": "r2", "cfg.limit": 1.5})
    config = store.declare_model(Config, prefix="cfg")
    assert config.motor.kp == 2.0 and config.name == "r2" and config.limit == 1.5
    assert store.get("cfg.motor.kp") == 2.0
    assert store.get_model(Config, prefix="cfg") == config


def test_an_instance_gives_the_defaults() -> None:
    store = ParameterStore("/n")
    config = store.declare_model(Config(name="given", motor=Motor(kp=3.0)))
    assert (config.name, config.motor.kp) == ("given", 3.0)
    assert store.get("motor.kp") == 3.0


def test_later_sets_are_validated_through_the_model() -> None:
    store = ParameterStore("/n")
    store.declare_model(Config)
    result = store.set("rate", -1.0)
    assert not result
    assert result.reason.startswith("rejected by Config: rate: Value error, rate must be positive")
    assert "outside the range" in store.set("motor.kp", 11.0).reason
    assert "rejected by Config: mode" in store.set("mode", "turbo").reason
    assert "rejected by Config: motor.ki" in store.set("motor.ki", -2.0).reason
    assert store.set("rate", 5.0) and store.set("limit", 2.0)
    assert store.get_model(Config).rate == 5.0
    assert store.get_model(Config).limit == 2.0
    with pytest.raises(ParameterError, match="belongs to model Config"):
        store.undeclare("rate")


def test_model_rejected_values_fail_the_declaration() -> None:
    store = ParameterStore("/n", {"rate": -5.0})
    with pytest.raises(ParameterError, match="cannot declare Config: rejected by Config: rate"):
        store.declare_model(Config)
    assert store.names() == []  # nothing declared when any field fails


def test_required_fields_need_an_override() -> None:
    class Needs(BaseModel):
        port: int

    with pytest.raises(ParameterError, match=r"Needs.port has no default"):
        ParameterStore("/n").declare_model(Needs)
    store = ParameterStore("/n", {"port": 8080})
    assert store.declare_model(Needs).port == 8080


def test_unsupported_fields_are_named() -> None:
    class Odd(BaseModel):
        mapping: dict[str, int] = {}

    with pytest.raises(ParameterError, match=r"field 'mapping' of Odd .* cannot be a parameter"):
        ParameterStore("/n").declare_model(Odd)


def test_model_fields_cannot_clash_with_declared_parameters() -> None:
    store = ParameterStore("/n")
    store.declare("name", "x")
    with pytest.raises(ParameterError, match="'name' is already declared"):
        store.declare_model(Config)
    with pytest.raises(ParameterError, match="was not declared"):
        store.get_model(Config)
