"""The YAML loader of configs: no duplicate keys, bounded aliases and nesting, 1e5 a float.

Kept apart from :mod:`sgpgrid.app.config`, which turns the parsed mapping into a config.
"""

from __future__ import annotations

import re
from typing import Any

import yaml

from sgpgrid.workspace.grid import short_repr

_MAX_DEPTH = 64  # YAML nesting; a config needs 4 levels, and deeper input exhausts the stack
MAX_EXPANDED = 10_000  # YAML nodes that aliases may add; a whole config has a few hundred


def parse_yaml(text: str) -> Any:
    """Parse one YAML document with :class:`ConfigLoader`.

    Raises
    ------
    yaml.YAMLError
        For invalid YAML, and for what a config may not contain (duplicate keys, recursive
        aliases or aliases adding more than ``MAX_EXPANDED`` nodes, nesting deeper than 64).
    """
    loader = ConfigLoader(text)
    try:
        return loader.get_single_data()
    finally:
        loader.dispose()


class Refused(yaml.MarkedYAMLError):
    """Valid YAML that a config may not contain; ``problem`` says what, the mark where."""


class ConfigLoader(yaml.SafeLoader):
    """A SafeLoader for configs: no duplicate keys, bounded aliases and nesting, 1e5 a float.

    Duplicate keys would silently keep the last value. Aliases may repeat a value (PyYAML's
    dumper writes them for shared lists), but not expand to more than ``MAX_EXPANDED`` nodes:
    a few hundred bytes of nested aliases expand to millions of values, so they are counted
    while the document is composed, before any value is built. PyYAML's YAML 1.1 float
    pattern needs a dot, so ``1e308`` was a string.
    """

    def __init__(self, stream):
        super().__init__(stream)
        self._depth = 0
        self._expanded = 0  # nodes added by aliases so far
        self._sizes: dict[int, int] = {}  # id(node) -> nodes once its aliases are written out
        self._open: set[str] = set()  # anchors of the collections being composed

    def compose_node(self, parent, index):
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent):
            self._count_alias(event)
            return super().compose_node(parent, index)
        self._depth += 1
        anchor = getattr(event, "anchor", None)
        if anchor is not None:
            self._open.add(anchor)
        try:
            if self._depth > _MAX_DEPTH:
                raise Refused(
                    problem=f"nested more than {_MAX_DEPTH} levels deep",
                    problem_mark=event.start_mark,
                )
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1
            self._open.discard(anchor)

    def _count_alias(self, event) -> None:
        """Refuse an alias to its own ancestor, or one that takes the expansion too far."""
        name = event.anchor if len(event.anchor) <= 30 else event.anchor[:27] + "..."
        if event.anchor in self._open:
            raise Refused(
                problem=f"the YAML alias *{name} refers to a value that contains it",
                problem_mark=event.start_mark,
            )
        node = self.anchors.get(event.anchor)
        if node is None:  # PyYAML reports the undefined alias
            return
        self._expanded += self._size(node)
        if self._expanded > MAX_EXPANDED:
            raise Refused(
                problem=f"YAML aliases (here *{name}) expand to more than {MAX_EXPANDED:,} "
                "values; a config needs a few hundred, write them out",
                problem_mark=event.start_mark,
            )

    def _size(self, node) -> int:
        """Nodes of a finished node with its aliases written out, capped above MAX_EXPANDED."""
        key = id(node)
        if key not in self._sizes:
            if isinstance(node, yaml.SequenceNode):
                children = node.value
            elif isinstance(node, yaml.MappingNode):
                children = [child for pair in node.value for child in pair]
            else:
                children = []
            total = 1
            for child in children:  # depth is bounded by _MAX_DEPTH, so recursion is safe
                total = min(total + self._size(child), MAX_EXPANDED + 1)
            self._sizes[key] = total
        return self._sizes[key]

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            first_of = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=deep)
                try:
                    first = first_of.setdefault(key, key_node)
                except TypeError:  # unhashable: the base class reports it
                    continue
                if first is not key_node:
                    raise Refused(
                        problem=f"duplicate key {short_repr(key)} (first on line "
                        f"{first.start_mark.line + 1}); give each key once",
                        problem_mark=key_node.start_mark,
                    )
        return super().construct_mapping(node, deep=deep)


# YAML 1.2 floats without a dot (1e308, 1E5, -2e-3, 1.5e3): appended after PyYAML's own
# resolvers, so it only sees what they left as strings; 1e309 becomes inf and is refused.
ConfigLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+.0123456789"),
)


def yaml_message(exc: yaml.YAMLError) -> str:
    """One line: 'line L, column C: problem' (PyYAML's own text spans several lines)."""
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None)
    if problem is None:
        problem = str(exc)
    where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
    text = " ".join(f"{where}{problem}".split())
    return text if len(text) <= 200 else text[:197] + "..."
