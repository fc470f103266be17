"""``--set path=value`` overrides applied to a raw experiment dict before validation."""

from __future__ import annotations

from typing import Any

import yaml

from toolkit.errors import ConfigError


def _parse_path(path: str) -> list[str | int]:
    parts: list[str | int] = []
    for token in path.replace("]", "").replace("[", ".").split("."):
        if token == "":
            continue
        parts.append(int(token) if token.lstrip("-").isdigit() else token)
    return parts


def apply_override(data: dict[str, Any], assignment: str) -> None:
    """Apply one ``a.b[1].c=value`` assignment in place; the value is parsed as YAML.

    Parameters
    ----------
    data : dict
        Raw experiment mapping (modified in place).
    assignment : str
        ``path=value``, e.g. ``seeds=[0,1]`` or ``backends[0].params.population=20``.
    """
    if "=" not in assignment:
        raise ConfigError(f"--set {assignment!r}: expected path=value")
    path_text, value_text = assignment.split("=", 1)
    parts = _parse_path(path_text.strip())
    if not parts:
        raise ConfigError(f"--set {assignment!r}: empty field path")
    value = yaml.safe_load(value_text) if value_text.strip() else ""
    node: Any = data
    for depth, part in enumerate(parts[:-1]):
        node = _child(node, part, parts[: depth + 1], assignment)
    last = parts[-1]
    if isinstance(node, list):
        if not isinstance(last, int) or not -len(node) <= last < len(node):
            raise ConfigError(f"--set {assignment!r}: no list item {last!r} at {path_text}")
        node[last] = value
    elif isinstance(node, dict):
        node[last] = value
    else:
        raise ConfigError(f"--set {assignment!r}: {path_text} is not inside a mapping or list")


def _child(node: Any, part: str | int, where: list, assignment: str) -> Any:
    if isinstance(node, list) and isinstance(part, int) and -len(node) <= part < len(node):
        if isinstance(node[part], str):  # a registered name given alone: make it a mapping
            node[part] = {"name": node[part]}
        return node[part]
    if isinstance(node, dict):
        return node.setdefault(part, {})
    shown = ".".join(map(str, where))
    raise ConfigError(f"--set {assignment!r}: cannot descend into {shown}")
