"""Turn pydantic validation errors into one line per problem, naming the field path."""

from __future__ import annotations

import difflib
from collections.abc import Sequence
from typing import Any, TypeVar

from pydantic import BaseModel, ValidationError

from toolkit.config.yaml_source import FieldPath
from toolkit.errors import ConfigError

M = TypeVar("M", bound=BaseModel)


def format_path(path: Sequence[str | int]) -> str:
    """``("backends", 1, "params", "seed")`` -> ``"backends[1].params.seed"``."""
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


class Problem:
    """One validation problem: where (field path) and what."""

    def __init__(self, path: FieldPath, message: str):
        self.path = tuple(path)
        self.message = message

    def render(self, source=None) -> str:
        """``file:line: field: message`` (file and line when the source YAML is known)."""
        field = format_path(self.path) or "(top level)"
        if source is None:
            return f"{field}: {self.message}"
        line = source.line_of(self.path)
        where = f"{source.path}:{line}" if line else str(source.path)
        return f"{where}: {field}: {self.message}"


def problems_from(error: ValidationError, model: type[BaseModel], prefix: FieldPath) -> list[Problem]:
    """Convert a pydantic error into :class:`Problem` s, suggesting names for unknown fields."""
    problems = []
    for item in error.errors():
        loc = tuple(item["loc"])
        message = item["msg"]
        if item["type"] == "extra_forbidden":
            message = "unknown field" + _suggest(model, loc)
        elif item["type"] == "missing":
            message = "required field is missing"
        problems.append(Problem(prefix + loc, message))
    return problems


def _suggest(model: type[BaseModel], loc: FieldPath) -> str:
    fields = _fields_at(model, loc[:-1])
    close = difflib.get_close_matches(str(loc[-1]), fields, n=1, cutoff=0.6)
    known = f" (known: {', '.join(fields)})" if fields else ""
    return f"; did you mean {close[0]!r}?" if close else known


def _fields_at(model: type[BaseModel], loc: FieldPath) -> list[str]:
    current: Any = model
    for part in loc:
        if isinstance(part, int):
            continue
        info = getattr(current, "model_fields", {}).get(part)
        if info is None:
            return []
        current = info.annotation
    return list(getattr(current, "model_fields", {}))


def validate_model(model: type[M], data: Any, where: str = "", prefix: FieldPath = ()) -> M:
    """Validate ``data`` against ``model`` or raise :class:`ConfigError` listing every problem."""
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        lines = [p.render() for p in problems_from(exc, model, prefix)]
        head = f"{where}: " if where else ""
        raise ConfigError(head + "; ".join(lines)) from None
