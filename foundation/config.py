"""Typed, validated configuration (docs/design.md §4): every section a ``StrictModel`` (unknown keys are
errors, values immutable), read from TOML by ``load_config``, which turns validation errors into messages
that name the key.

Every problem is reported at once, one line each, as ``section.key: what is wrong (allowed: range)``,
so a user fixes a file in one pass instead of one error per start.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any, TypeVar

import annotated_types
import pydantic

ModelT = TypeVar("ModelT", bound=pydantic.BaseModel)


class ConfigError(ValueError):
    """A configuration file or value is invalid. The message names the file, the key and the allowed range."""


class StrictModel(pydantic.BaseModel):
    """Unknown keys are errors, values immutable, a number NaN or infinite is refused (no limit, weight or
    period is meaningful as either: a NaN weight would start a planner whose costs never compare), and a
    ``bool`` field takes only ``true`` or ``false`` (not ``"yes"`` or ``1``, which would read as true)."""

    model_config = pydantic.ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    @pydantic.field_validator("*", mode="before")
    @classmethod
    def _a_bool_is_true_or_false(cls, value: Any, info: pydantic.ValidationInfo) -> Any:
        if cls.model_fields[info.field_name].annotation is bool and not isinstance(value, bool):
            raise ValueError(f"must be true or false, not {value!r}")
        return value


def load_config(path: str | Path, model: type[ModelT]) -> ModelT:
    """Read ``path`` (TOML) and validate it as ``model``; raises ConfigError naming the file and keys."""
    path = Path(path)
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"{path}: configuration file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: cannot read configuration file: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from None
    return parse_config(raw, model, source=str(path))


def parse_config(raw: dict[str, Any], model: type[ModelT], source: str = "<config>") -> ModelT:
    """Validate an already-parsed mapping as ``model``; raises ConfigError with one line per problem."""
    try:
        return model.model_validate(raw)
    except pydantic.ValidationError as exc:
        lines = [_describe(model, err) for err in exc.errors()]
        raise ConfigError(f"{source}: invalid configuration:\n  " + "\n  ".join(lines)) from None


def _describe(model: type[pydantic.BaseModel], err: Any) -> str:
    key = ".".join(str(part) for part in err["loc"]) or "<root>"
    if err["type"] == "extra_forbidden":
        return f"{key}: unknown key (check the spelling; allowed keys: {', '.join(_keys_at(model, err['loc'][:-1]))})"
    allowed = _allowed_range(model, err["loc"])
    suffix = f" (allowed: {allowed})" if allowed else ""
    given = f" (given: {err['input']!r})" if err["type"] != "missing" else ""
    return f"{key}: {err['msg']}{given}{suffix}"


def _field_at(model: type[pydantic.BaseModel], loc: tuple) -> Any:
    """The FieldInfo at a location path, or None where the path leaves the model tree."""
    current: Any = model
    field = None
    for part in loc:
        if not (isinstance(current, type) and issubclass(current, pydantic.BaseModel)):
            return None
        field = current.model_fields.get(str(part))
        if field is None:
            return None
        current = field.annotation
    return field


def _keys_at(model: type[pydantic.BaseModel], loc: tuple) -> list[str]:
    if loc:
        field = _field_at(model, loc)
        model = field.annotation if field is not None else model
    if isinstance(model, type) and issubclass(model, pydantic.BaseModel):
        return sorted(model.model_fields)
    return []


def _allowed_range(model: type[pydantic.BaseModel], loc: tuple) -> str:
    field = _field_at(model, loc)
    if field is None:
        return ""
    low = high = ""
    for meta in field.metadata:
        if isinstance(meta, annotated_types.Gt):
            low = f"{meta.gt} < x"
        elif isinstance(meta, annotated_types.Ge):
            low = f"{meta.ge} ≤ x"
        elif isinstance(meta, annotated_types.Lt):
            high = f"x < {meta.lt}"
        elif isinstance(meta, annotated_types.Le):
            high = f"x ≤ {meta.le}"
    if low and high:
        return low + high[1:]
    return low or high
