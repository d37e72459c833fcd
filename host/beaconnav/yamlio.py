"""YAML loading that remembers where every value came from, for errors that name a line.

The one YAML loader of every input (the input policy, docs/input-output-policy.md): it refuses
anchors, aliases and merge keys (``&a``, ``*a``, ``<<``), so an alias bomb or a recursive alias
fails at the first ``&`` in microseconds instead of expanding; it refuses files over
``limits.MAX_YAML_BYTES`` and nesting deeper than ``limits.MAX_YAML_DEPTH``; the text is
parsed once into nodes, which give both the data and the line of every field.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import jsonschema
import yaml

from beaconnav.errors import InputFileError
from beaconnav.limits import MAX_ABS_NUMBER, MAX_YAML_BYTES, MAX_YAML_DEPTH, is_bounded_number

JsonPath = tuple[str | int, ...]


@dataclass
class LocatedYaml:
    """Plain YAML data plus the 1-based line of every mapping key / sequence item."""

    path: Path
    data: Any
    lines: dict[JsonPath, int] = field(default_factory=dict)

    def line_of(self, where: Sequence[str | int]) -> int | None:
        key = tuple(where)
        while key:
            if key in self.lines:
                return self.lines[key]
            key = key[:-1]
        return self.lines.get((), None)

    def error(self, where: Sequence[str | int], problem: str) -> InputFileError:
        return InputFileError(self.path, problem, self.line_of(where))


class _Refused(yaml.MarkedYAMLError):
    """A YAML feature the input policy does not accept, at a place in the file."""


class _StrictLoader(yaml.SafeLoader):
    """SafeLoader without anchors, aliases or merge keys, and with a nesting limit."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent: yaml.Node | None, index: int) -> yaml.Node | None:
        event: Any = self.peek_event()  # type: ignore[no-untyped-call]
        mark: Any = event.start_mark
        if isinstance(event, yaml.AliasEvent):
            raise _Refused(problem="aliases (*name) are not accepted", problem_mark=mark)
        if getattr(event, "anchor", None) is not None:
            raise _Refused(
                problem="anchors (&name) are not accepted; write the value out",
                problem_mark=event.start_mark,
            )
        self._depth += 1
        try:
            if self._depth > MAX_YAML_DEPTH:
                raise _Refused(
                    problem=f"nested deeper than {MAX_YAML_DEPTH} levels",
                    problem_mark=event.start_mark,
                )
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def flatten_mapping(self, node: yaml.MappingNode) -> None:
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                raise _Refused(
                    problem="merge keys (<<) are not accepted; write the keys out",
                    problem_mark=key_node.start_mark,
                )
        super().flatten_mapping(node)


def _parse(text: str) -> tuple[yaml.Node | None, Any]:
    """The document's node tree and its data, from one pass over the text."""
    loader = _StrictLoader(text)
    try:
        node = loader.get_single_node()
        data = None if node is None else loader.construct_document(node)
    finally:
        loader.dispose()
    return node, data


def _walk(node: yaml.Node, here: JsonPath, lines: dict[JsonPath, int]) -> None:
    lines[here] = node.start_mark.line + 1
    if isinstance(node, yaml.MappingNode):
        for key_node, value_node in node.value:
            key = key_node.value if isinstance(key_node, yaml.ScalarNode) else str(key_node)
            _walk(value_node, (*here, key), lines)
            lines[(*here, key)] = key_node.start_mark.line + 1
    elif isinstance(node, yaml.SequenceNode):
        for index, item in enumerate(node.value):
            _walk(item, (*here, index), lines)


def load_located_yaml(path: str | Path, what: str = "YAML file") -> LocatedYaml:
    """Read ``path`` as YAML; a missing file or a syntax error becomes an InputFileError."""
    source = Path(path)
    try:
        with open(source, "rb") as handle:
            raw = handle.read(MAX_YAML_BYTES + 1)
    except FileNotFoundError:
        raise InputFileError(source, f"{what} does not exist") from None
    except IsADirectoryError:
        raise InputFileError(source, f"cannot read {what}: it is a directory") from None
    except OSError as error:
        raise InputFileError(source, f"cannot read {what}: {error.strerror or error}") from None
    if len(raw) > MAX_YAML_BYTES:
        raise InputFileError(
            source, f"{what} is larger than {MAX_YAML_BYTES // (1024 * 1024)} MiB; not a {what}"
        )
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as error:
        raise InputFileError(
            source, f"cannot read {what}: not UTF-8 text (byte {error.start})"
        ) from None
    try:
        node, data = _parse(text)
    except _Refused as error:
        mark = error.problem_mark
        raise InputFileError(
            source, f"{error.problem}", None if mark is None else mark.line + 1
        ) from None
    except ValueError as error:
        # int() refuses integers longer than 4300 digits, date() an impossible date.
        first = str(error).split(";")[0]
        raise InputFileError(source, f"not valid YAML: a value cannot be read ({first})") from None
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        line = mark.line + 1 if mark is not None else None
        # One line: PyYAML's own text adds a second one quoting the stream.
        problem = getattr(error, "problem", None) or str(error).splitlines()[0]
        raise InputFileError(source, f"not valid YAML: {problem}", line) from None
    lines: dict[JsonPath, int] = {}
    if node is not None:
        _walk(node, (), lines)
    return LocatedYaml(source, data, lines)


def _describe(where: Sequence[str | int]) -> str:
    text = ""
    for part in where:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text or "(top level)"


def validate(located: LocatedYaml, schema: dict[str, Any]) -> None:
    """Check ``located.data``: numbers bounded, then the JSON Schema.

    Every number anywhere must be finite with magnitude at most ``limits.MAX_ABS_NUMBER``
    (ints included: a 400-digit integer is refused here, before anything converts it).
    Raises an InputFileError naming the offending field and its line.
    """
    _reject_unbounded(located, located.data, ())
    validator = jsonschema.Draft202012Validator(schema)
    errors = sorted(validator.iter_errors(located.data), key=lambda e: list(e.absolute_path))
    if errors:
        best = jsonschema.exceptions.best_match(errors) or errors[0]
        where = list(best.absolute_path)
        message = best.message
        if len(message) > 200:  # jsonschema quotes the whole offending value
            message = message[:200] + "..."
        raise located.error(where, f"field {_describe(where)}: {message}")


def _reject_unbounded(located: LocatedYaml, value: Any, where: JsonPath) -> None:
    if isinstance(value, float) and not math.isfinite(value):
        raise located.error(where, f"field {_describe(where)}: {value} is not a finite number")
    is_number = isinstance(value, int | float) and not isinstance(value, bool)
    if is_number and not is_bounded_number(value):
        bits = value.bit_length() if isinstance(value, int) else 0
        shown = f"an integer of {bits} bits" if bits > 64 else f"{value:g}"
        raise located.error(
            where,
            f"field {_describe(where)}: {shown} is outside the accepted range "
            f"+-{MAX_ABS_NUMBER:.0f}",
        )
    if isinstance(value, dict):
        for key, item in value.items():
            _reject_unbounded(located, item, (*where, key))
    elif isinstance(value, list):
        for index, item in enumerate(value):
            _reject_unbounded(located, item, (*where, index))
