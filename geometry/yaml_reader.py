"""Safe reading of the YAML files a user writes (scene files, bridge files): bytes to located nodes.

Every YAML file a user hands us goes through `read_text` and `compose_located`, so that hostile
or careless input gives an `InputError` at `file:line:col`, fast and in bounded memory, instead
of a traceback, a hang or gigabytes:

- the file is read as bytes, at most `MAX_BYTES`; it must be UTF-8 without control characters
  (NUL included; tab, newline and carriage return are text);
- the parser is libyaml's (`yaml.CSafeLoader`) where PyYAML has it, PyYAML's own otherwise;
  only its events are used: the composer here is iterative and counts as it goes;
- a document has at most `MAX_NODES` nodes, counting each alias as the nodes it stands for, and
  aliases stand for at most `MAX_ALIAS_NODES` nodes in all (an alias bomb fails at the alias
  that crosses the bound, without expanding anything); an alias inside its own anchor (a
  recursive alias) is refused;
- nesting is at most `MAX_DEPTH` levels, aliases expanded;
- a scalar that cannot be built (a date that does not exist, an integer of more digits than
  Python converts) is an error at that scalar;
- names and values echoed in messages are shortened (`geometry.errors.shorten`).

`LocatedNode` keeps, for every value, where it was written, so that the readers that check
meaning (`geometry.scene_file`, `afp_pddl.tamp.binding`) can say where a wrong value is.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from geometry.errors import InputError, Location, shorten

MAX_BYTES = 16 * 1024 * 1024
MAX_NODES = 200_000  # a scene of 20 000 poses has about 160 000
MAX_ALIAS_NODES = 50_000
MAX_DEPTH = 64

_SafeLoader: Any = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class _Loader(_SafeLoader):
    """PyYAML's safe loader (libyaml's where present) that also reads an exponent without a
    decimal point (`1e-3`, `2E5`) as a number, as YAML 1.2 and JSON do, not as a string."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?[0-9][0-9_]*(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"), list("-+0123456789"))
_MERGE_TAG = "tag:yaml.org,2002:merge"
_STR_TAG = "tag:yaml.org,2002:str"
# what YAML 1.1 calls printable (its section 5.1), i.e. everything else is refused
_NOT_PRINTABLE = re.compile("[^\t\n\r\x20-\x7e\x85\xa0-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")


# ----------------------------------------------------------------------------- bytes to text


def read_text(path: str | Path, what: str, missing: str | None = None) -> str:
    """The text of the user file `path`, checked as above; `what` names it in errors ("scene
    file"), `missing` replaces the message for a file that does not exist."""
    source = str(path)
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_BYTES + 1)  # never more: the file may be huge or endless
    except FileNotFoundError:
        raise InputError(missing or f"cannot read {what}: no such file",
                         Location(source)) from None
    except OSError as exc:
        raise InputError(f"cannot read {what}: {exc.strerror or exc}", Location(source)) \
            from None
    if len(data) > MAX_BYTES:
        head = data[:MAX_BYTES]
        line = head.count(b"\n") + 1
        col = MAX_BYTES - (head.rfind(b"\n") + 1) + 1
        raise InputError(f"{what} is larger than {MAX_BYTES // (1024 * 1024)} MiB, the most "
                         "this reader accepts (here is its first byte beyond that)",
                         Location(source, line, col))
    return decode(data, source, what)


def decode(data: bytes, source: str | None, what: str = "file") -> str:
    """`data` as UTF-8 text without control characters, else an InputError at the first bad
    byte or character."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line, col = _position(data[:exc.start].decode("utf-8"), exc.start)
        raise InputError(f"{what} is not UTF-8 text: byte 0x{data[exc.start]:02x} cannot "
                         "start or continue a character here", Location(source, line, col)) \
            from None
    return check_printable(text, source, what)


def check_printable(text: str, source: str | None, what: str = "file") -> str:
    """`text` itself, or an InputError at its first character that YAML does not accept."""
    bad = _NOT_PRINTABLE.search(text)
    if bad is not None:
        line, col = _position(text, bad.start())
        ch = ord(bad.group())
        name = "a NUL byte" if ch == 0 else f"the control character U+{ch:04X}"
        raise InputError(f"{what} contains {name}; expected text", Location(source, line, col))
    return text


def _position(text: str, index: int) -> tuple[int, int]:
    """1-based (line, column) of character `index` of `text`."""
    start = text.rfind("\n", 0, index) + 1
    return text.count("\n", 0, index) + 1, index - start + 1


# ----------------------------------------------------------------------------- text to nodes


@dataclass
class _Open:
    """A sequence or mapping being composed: its node, its anchor and what it holds so far."""

    node: yaml.CollectionNode
    anchor: str | None
    is_seq: bool
    key: yaml.Node | None = None
    size: int = 1
    height: int = 0


@dataclass
class _Composer:
    """Builds the node tree of one document from parser events, within the bounds above.

    Each node comes with its size (nodes, aliases expanded) and height, so that an alias adds
    what it stands for to the counts without being expanded."""

    loader: Any
    source: str | None
    anchors: dict[str, tuple[yaml.Node, int, int]] = field(default_factory=dict)
    open_anchors: set[str] = field(default_factory=set)
    tags: dict[tuple[str, bool], str] = field(default_factory=dict)
    nodes: int = 0
    aliased: int = 0

    def fail(self, message: str, mark: yaml.Mark) -> InputError:
        return InputError(message, Location(self.source, mark.line + 1, mark.column + 1))

    def compose(self) -> yaml.Node:
        stack: list[_Open] = []
        while True:
            event = self.loader.get_event()
            kind = type(event)
            if kind is yaml.ScalarEvent:
                done = (self.scalar(event, len(stack)), 1, 1)
            elif kind is yaml.MappingStartEvent or kind is yaml.SequenceStartEvent:
                stack.append(self.open(event, len(stack)))
                continue
            elif kind is yaml.MappingEndEvent or kind is yaml.SequenceEndEvent:
                top = stack.pop()
                top.node.end_mark = event.end_mark
                done = (top.node, top.size, top.height + 1)
                if top.anchor is not None:
                    self.anchors[top.anchor] = done
                    self.open_anchors.discard(top.anchor)
            elif kind is yaml.AliasEvent:
                done = self.alias(event, len(stack))
            else:
                raise self.fail(f"unexpected YAML event {kind.__name__}", event.start_mark)
            if not stack:
                return done[0]
            parent = stack[-1]
            node, size, height = done
            parent.size += size
            if height > parent.height:
                parent.height = height
            if parent.is_seq:
                parent.node.value.append(node)
            elif parent.key is None:
                parent.key = node
            else:
                parent.node.value.append((parent.key, node))
                parent.key = None

    def scalar(self, event: yaml.ScalarEvent, depth: int) -> yaml.ScalarNode:
        self.count(1, depth + 1, event.start_mark)
        tag = event.tag
        if tag is None or tag == "!":
            memo = (event.value, event.implicit[0])
            tag = self.tags.get(memo)
            if tag is None:
                tag = self.tags[memo] = self.loader.resolve(yaml.ScalarNode, event.value,
                                                            event.implicit)
        node = yaml.ScalarNode(tag, event.value, event.start_mark, event.end_mark, event.style)
        if event.anchor is not None:
            self.check_anchor(event)
            self.anchors[event.anchor] = (node, 1, 1)
        return node

    def alias(self, event: yaml.AliasEvent, depth: int) -> tuple[yaml.Node, int, int]:
        name = event.anchor
        if name in self.open_anchors:
            raise self.fail(f"recursive alias *{shorten(name)}: it is inside its own anchor "
                            f"&{shorten(name)}", event.start_mark)
        if name not in self.anchors:
            raise self.fail(f"undefined alias *{shorten(name)}", event.start_mark)
        node, size, height = self.anchors[name]
        self.aliased += size
        if self.aliased > MAX_ALIAS_NODES:
            raise self.fail(f"aliases expand to more than {MAX_ALIAS_NODES} nodes, the most "
                            "this reader accepts", event.start_mark)
        self.count(size, depth + height, event.start_mark)
        return node, size, height

    def open(self, event: yaml.CollectionStartEvent, depth: int) -> _Open:
        self.count(1, depth + 1, event.start_mark)
        is_seq = type(event) is yaml.SequenceStartEvent
        kind = yaml.SequenceNode if is_seq else yaml.MappingNode
        tag = event.tag
        if tag is None or tag == "!":
            tag = self.loader.resolve(kind, None, event.implicit)
        node = kind(tag, [], event.start_mark, None, flow_style=event.flow_style)
        if event.anchor is not None:
            self.check_anchor(event)
            self.open_anchors.add(event.anchor)
        return _Open(node, event.anchor, is_seq)

    def check_anchor(self, event: yaml.NodeEvent) -> None:
        name = event.anchor
        if name in self.anchors or name in self.open_anchors:
            raise self.fail(f"duplicate anchor &{shorten(name)}", event.start_mark)

    def count(self, size: int, depth: int, mark: yaml.Mark) -> None:
        self.nodes += size
        if self.nodes > MAX_NODES:
            raise self.fail(f"more than {MAX_NODES} YAML nodes (aliases counted as what they "
                            "stand for), the most this reader accepts", mark)
        if depth > MAX_DEPTH:
            raise self.fail(f"nested more than {MAX_DEPTH} levels deep, the most this reader "
                            "accepts", mark)


def compose(text: str, source: str | None) -> tuple[yaml.Node | None, Any]:
    """The root node of the single YAML document in `text` (None for no document) and the
    loader whose constructor builds its scalars; InputError on bad YAML or a bound crossed."""
    check_printable(text, source)
    loader = _Loader(text)
    try:
        loader.get_event()  # stream start
        if loader.check_event(yaml.StreamEndEvent):
            return None, loader
        loader.get_event()  # document start
        root = _Composer(loader, source).compose()
        loader.get_event()  # document end
        if not loader.check_event(yaml.StreamEndEvent):
            mark = loader.peek_event().start_mark
            raise InputError("expected a single YAML document, found another one",
                             Location(source, mark.line + 1, mark.column + 1))
        return root, loader
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        loc = Location(source, mark.line + 1, mark.column + 1) if mark else Location(source)
        raise InputError(f"invalid YAML: {exc.problem or exc.context}", loc) from None
    except yaml.YAMLError as exc:
        raise InputError(f"invalid YAML: {shorten(str(exc), 200)}", Location(source)) from None


# ----------------------------------------------------------------------------- located nodes


@dataclass(frozen=True, slots=True)
class LocatedNode:
    """A YAML value and where it was written (line/col 1-based; None for data built in code).

    `value` is a dict of name -> (LocatedNode of the key, LocatedNode of the value) for a mapping,
    a list of LocatedNode for a sequence, or a plain scalar.
    """

    value: Any
    line: int | None = None
    col: int | None = None
    raw: str | None = None  # a scalar as written, so that a name like `yes` or `1` stays a name


Entries = dict[str, tuple[LocatedNode, LocatedNode]]


def compose_located(text: str, source: str | None) -> LocatedNode | None:
    """The located value of the YAML document `text` (None when it has none); `source` names
    the file in errors."""
    root, loader = compose(text, source)
    try:
        return None if root is None else _Locator(loader, source).node(root)
    finally:
        loader.dispose()


def load_located(path: str | Path, what: str, missing: str | None = None
                 ) -> LocatedNode | None:
    """`read_text` then `compose_located`: the located value of the YAML file `path`."""
    return compose_located(read_text(path, what, missing), str(path))


@dataclass
class _Locator:
    """Turns composed nodes into located ones (YAML merge keys applied, scalars constructed)."""

    loader: Any
    source: str | None

    def where(self, node: yaml.Node) -> Location:
        return Location(self.source, node.start_mark.line + 1, node.start_mark.column + 1)

    def node(self, node: yaml.Node) -> LocatedNode:
        line, col = node.start_mark.line + 1, node.start_mark.column + 1
        if isinstance(node, yaml.MappingNode):
            return LocatedNode(self.entries(node), line, col)
        if isinstance(node, yaml.SequenceNode):
            return LocatedNode([self.node(v) for v in node.value], line, col)
        return LocatedNode(self.scalar(node), line, col, node.value)

    def scalar(self, node: yaml.Node) -> Any:
        if node.tag == _STR_TAG:
            return node.value
        try:
            return self.loader.construct_object(node, deep=True)
        except yaml.MarkedYAMLError as exc:
            raise InputError(f"invalid YAML: {exc.problem or exc.context}", self.where(node)) \
                from None
        except (ValueError, OverflowError, TypeError) as exc:
            raise InputError(f"cannot read the value {shorten(node.value)!r}: "
                             f"{shorten(str(exc), 120)}", self.where(node)) from None

    def entries(self, node: yaml.MappingNode) -> Entries:
        """A mapping's entries: merged ones (`<<: *x` or `<<: [*x, *y]`, the first of a list
        winning) under its own, which may override them but not repeat each other."""
        merged: Entries = {}
        own: Entries = {}
        merge_key: yaml.Node | None = None
        for k, v in node.value:
            if not isinstance(k, yaml.ScalarNode):
                raise InputError("expected a name as a key", self.where(k))
            if k.tag == _MERGE_TAG:
                if merge_key is not None:
                    raise InputError("duplicate merge key << (first written at line "
                                     f"{merge_key.start_mark.line + 1}); merge a list instead: "
                                     "<<: [*a, *b]", self.where(k))
                merge_key = k
                for sub in self.merge_sources(v):
                    merged.update(self.entries(sub))
                continue
            name = k.value
            if name in own:
                first = own[name][0]
                raise InputError(f"duplicate key {shorten(name)!r} (first written at line "
                                 f"{first.line})", self.where(k))
            kline, kcol = k.start_mark.line + 1, k.start_mark.column + 1
            own[name] = (LocatedNode(name, kline, kcol), self.node(v))
        for name in own:
            merged.pop(name, None)
        return merged | own

    def merge_sources(self, v: yaml.Node) -> list[yaml.MappingNode]:
        """The mappings a merge key's value names, in increasing precedence."""
        if isinstance(v, yaml.MappingNode):
            return [v]
        if isinstance(v, yaml.SequenceNode) and all(isinstance(s, yaml.MappingNode)
                                                    for s in v.value):
            return list(reversed(v.value))
        raise InputError("expected a mapping or a list of mappings to merge (<<)", self.where(v))


def from_python(data: Any) -> LocatedNode:
    """Already-parsed data as located nodes without places (keys as strings)."""
    if isinstance(data, dict):
        return LocatedNode({str(k): (LocatedNode(str(k)), from_python(v))
                            for k, v in data.items()})
    if isinstance(data, (list, tuple)):
        return LocatedNode([from_python(v) for v in data])
    return LocatedNode(data)
