"""Reading problem files strictly (YAML 1.2 booleans and floats, no duplicate keys, bounded size) and
the one-line `ProblemError` every mistake in a problem file raises."""
from __future__ import annotations

import os
import re
from typing import Any

import yaml

__all__ = ["MAX_FILE_BYTES", "MAX_NODES", "ProblemError", "read_yaml"]


class ProblemError(ValueError):
    """A problem file is wrong; ``str(err)`` is the one line ``"<path>: <field>: <message>"``, or
    ``"<path>: <message>"`` for an error about the whole file (no field applies)."""

    def __init__(self, path: str | os.PathLike, field: str, message: str) -> None:
        """An error about `field` (empty, or ``-`` as older callers wrote it: the whole file) of the file at `path`."""
        self.path = _one_line(str(path))
        self.field = "" if field.strip() == "-" else _one_line(field)
        self.message = _one_line(message)
        where = f"{self.path}: {self.field}" if self.field else self.path
        super().__init__(f"{where}: {self.message}")

    def __reduce__(self) -> tuple[type, tuple[str, str, str]]:
        """Pickle by the three attributes (the constructor does not take the formatted text)."""
        return (type(self), (self.path, self.field, self.message))


def _one_line(text: str) -> str:
    """`text` with line breaks turned into spaces."""
    return " ".join(text.splitlines())


# --------------------------------------------------------------------------------------------
# Reading YAML


class _Loader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):  # libyaml when there is one
    """SafeLoader with YAML 1.2 booleans and floats, rejecting duplicate keys.

    Plain YAML 1.1 reads the goal key ``on:`` as the boolean true and ``1e-3`` as a string.
    """

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        """Build a mapping, failing on a key that appears twice."""
        seen: set = set()
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = self.construct_object(key_node, deep=True)
            try:
                duplicate = key in seen
            except TypeError:  # unhashable key; the constructor reports it
                continue
            if duplicate:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {key!r}", key_node.start_mark
                )
            seen.add(key)
        return super().construct_mapping(node, deep)


_BOOL_TAG = "tag:yaml.org,2002:bool"
_Loader.yaml_implicit_resolvers = {
    first: [(tag, rx) for tag, rx in resolvers if tag != _BOOL_TAG]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_Loader.add_implicit_resolver(_BOOL_TAG, re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF"))
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


MAX_FILE_BYTES = 1 << 20  # 1 MiB: the shipped problem files are a few kB
MAX_NODES = 1_000_000  # values in a document, counting each alias as a copy of what it names


def read_yaml(path: str | os.PathLike) -> Any:
    """The parsed contents of the YAML file at `path`.

    The work is bounded: a file over MAX_FILE_BYTES is refused unread, and a document whose
    aliases expand it to more than MAX_NODES values (a "billion laughs") or make it contain
    itself is refused before anything walks it.
    """
    try:
        with open(path, "rb") as f:
            raw = f.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise ProblemError(path, "", "no such file") from None
    except IsADirectoryError:
        raise ProblemError(path, "", "is a directory, not a file") from None
    except OSError as err:
        raise ProblemError(path, "", f"cannot read file: {err.strerror or err}") from None
    if len(raw) > MAX_FILE_BYTES:
        raise ProblemError(path, "", f"file is too large (over {MAX_FILE_BYTES // (1 << 20)} MB, "
                                      f"{MAX_FILE_BYTES} bytes, the limit for a problem file)")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise ProblemError(path, "", "not UTF-8 text") from None
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        if "*" in text:  # no alias without a '*'; without aliases the size is bounded by the file's
            _check_expansion(node, path)
        return loader.construct_document(node)
    except ProblemError:
        raise
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise ProblemError(path, "", f"invalid YAML{where}: {err.problem or err.context}") from None
    except yaml.YAMLError as err:
        raise ProblemError(path, "", f"invalid YAML: {err}") from None
    except (ValueError, TypeError, OverflowError) as err:  # e.g. an int of more than 4300 digits
        raise ProblemError(path, "", f"invalid YAML: a value cannot be read ({str(err)[:120]})") from None
    except RecursionError:
        raise ProblemError(path, "", "invalid YAML: nested too deeply") from None
    finally:
        loader.dispose()


def _children(node: yaml.Node) -> list[yaml.Node]:
    """The nodes directly under a composed YAML node (keys and values of a mapping)."""
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    return []


def _check_expansion(root: yaml.Node, path: str | os.PathLike) -> None:
    """Fail unless the document under `root` expands to at most MAX_NODES values and does not
    contain itself. An alias is the very node of its anchor, so this walks each node once
    (memoised expanded sizes), however much the aliases would expand."""
    sizes: dict[int, int] = {}
    in_progress: set[int] = set()  # the nodes on the current depth-first path
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]
    while stack:
        node, finished = stack.pop()
        key = id(node)
        if finished:
            in_progress.discard(key)
            size = 1 + sum(sizes[id(c)] for c in _children(node))
            if size > MAX_NODES:
                raise ProblemError(path, "", f"too large: its aliases expand the document to more than "
                                              f"{MAX_NODES} values")
            sizes[key] = size
            continue
        if key in sizes:
            continue
        if key in in_progress:
            mark = node.start_mark
            raise ProblemError(path, "", f"invalid YAML at line {mark.line + 1}, column {mark.column + 1}: "
                                          "an alias refers to a value that contains it (a recursive document)")
        in_progress.add(key)
        stack.append((node, True))
        stack.extend((c, False) for c in _children(node) if id(c) not in sizes)
