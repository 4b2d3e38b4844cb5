"""Error messages of experiment files: a pydantic error location -> the YAML line it names.

A validation error becomes one line ``FILE:LINE: key.path: what was expected``.
The line is found by walking the composed YAML node tree (``yaml.compose``)
along the pydantic error location, skipping the union tags pydantic puts in it
(``algorithm.ga.mutation.gaussian.sigma`` names ``algorithm.mutation.sigma``).
"""
from __future__ import annotations

import difflib
import re
from typing import Optional

import yaml

__all__ = ["line_of", "where", "describe", "format_error"]


def _node_at(root, loc):
    """Walk the composed YAML tree along ``loc``.

    Returns ``(node, key_node, path, found)`` where ``node`` is the deepest node
    found, ``key_node`` the mapping key that led to it (or None), ``path`` the
    elements of ``loc`` that matched keys/indices (union tags are skipped) and
    ``found`` whether all of ``loc`` was matched.
    """
    node, key_node, path = root, None, []
    for el in loc:
        if isinstance(node, yaml.MappingNode):
            hit = None
            for k, v in node.value:
                if isinstance(k, yaml.ScalarNode) and k.value == str(el):
                    hit = (k, v)
            if hit is None:
                if isinstance(el, str) and _is_union_tag(node, el):
                    continue
                path.append(str(el))
                return node, key_node, path, False
            key_node, node = hit
            path.append(str(el))
        elif isinstance(node, yaml.SequenceNode) and isinstance(el, int):
            if el >= len(node.value):
                path.append(str(el))
                return node, key_node, path, False
            node, key_node = node.value[el], None
            path.append(str(el))
        else:
            if isinstance(el, str) and node is not None and _is_union_tag(node, el):
                continue
            path.append(str(el))
            return node, key_node, path, False
    return node, key_node, path, True


_UNION_TAGS: Optional[frozenset] = None


def _schema() -> dict:
    from neuroevo.config.experiment import experiment_json_schema
    return experiment_json_schema()


def _union_tags() -> frozenset:
    """Every tag of every tagged union in the schema (names pydantic puts in error locations)."""
    global _UNION_TAGS
    if _UNION_TAGS is None:
        tags = set()

        def walk(node):
            if isinstance(node, dict):
                tags.update(node.get("discriminator", {}).get("mapping", {}))
                for v in node.values():
                    walk(v)
            elif isinstance(node, list):
                for v in node:
                    walk(v)
        walk(_schema())
        _UNION_TAGS = frozenset(tags)
    return _UNION_TAGS


def _is_union_tag(node, el) -> bool:
    """True if ``el`` is the value of this mapping's ``name`` key (a pydantic union tag),
    or a union tag the mapping does not name (a default inserted before validation)."""
    if isinstance(node, yaml.MappingNode) and not any(
            isinstance(k, yaml.ScalarNode) and k.value == "name" for k, _ in node.value):
        return el in _union_tags()
    if isinstance(node, yaml.MappingNode):
        for k, v in node.value:
            if isinstance(k, yaml.ScalarNode) and k.value == "name" and \
                    isinstance(v, yaml.ScalarNode) and v.value == el:
                return True
        return False
    return False


_TAG_MEMBERS = {
    "function-after", "function-before", "function-wrap", "function-plain",
}


def _clean_loc(loc, data) -> list:
    """Drop the union tags pydantic puts in error locations (walking the plain data)."""
    out, cur = [], data
    for el in loc:
        if isinstance(cur, dict):
            if el in cur:
                out.append(el)
                cur = cur[el]
                continue
            if isinstance(el, str) and (cur.get("name") == el or el in _TAG_MEMBERS
                                        or el.startswith(("tagged-union", "function-"))
                                        or ("name" not in cur and el in _union_tags())):
                continue
            out.append(el)
            cur = None
        elif isinstance(cur, list) and isinstance(el, int) and el < len(cur):
            out.append(el)
            cur = cur[el]
        else:
            if isinstance(el, str) and (el in _TAG_MEMBERS or el.startswith("function-")):
                continue
            out.append(el)
            cur = None
    return out


_KIND = {"mutation": "operator", "crossover": "operator", "selection": "operator",
         "algorithm": "algorithm", "backend": "backend", "task": "task", "encoding": "encoding"}


def describe(err: dict, kind: str = "name") -> str:
    """What was expected, for one pydantic error dict (``kind``: what a union tag names)."""
    t, ctx, inp = err["type"], err.get("ctx", {}) or {}, err.get("input")
    if t == "union_tag_invalid":
        tags = ctx.get("expected_tags", "")
        tags = ", ".join(s.strip().strip("'") for s in str(tags).split(","))
        return f"unknown {kind} {ctx.get('tag')!r} (expected one of: {tags})"
    if t == "union_tag_not_found":
        return "missing key 'name'"
    if t == "extra_forbidden":
        return "unknown key"
    if t == "missing":
        return "missing required key"
    if t in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        op = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<",
              "less_than_equal": "<="}[t]
        bound = ctx.get({"greater_than": "gt", "greater_than_equal": "ge", "less_than": "lt",
                         "less_than_equal": "le"}[t])
        if isinstance(bound, float) and bound.is_integer() and abs(bound) < 1e15:
            bound = int(bound)
        return f"expected a value {op} {bound}, got {inp!r}"
    if t in ("int_type", "int_parsing", "int_from_float"):
        return f"expected an integer, got {inp!r}"
    if t in ("float_type", "float_parsing"):
        return f"expected a number, got {inp!r}"
    if t in ("bool_type", "bool_parsing"):
        return f"expected true or false, got {inp!r}"
    if t in ("string_type",):
        return f"expected a string, got {inp!r}"
    if t in ("dict_type", "model_type", "model_attributes_type"):
        return f"expected a mapping, got {inp!r}"
    if t in ("list_type",):
        return f"expected a list, got {inp!r}"
    if t == "literal_error":
        return f"expected one of: {ctx.get('expected')}, got {inp!r}"
    if t == "string_pattern_mismatch":
        return f"expected letters, digits, '_', '.' or '-', got {inp!r}"
    if t == "string_too_short":
        return "expected a non-empty string"
    if t == "value_error":
        return str(ctx.get("error", err.get("msg", "")))
    return err.get("msg", t)


def format_error(err: dict, data, root, source: str) -> str:
    """``SOURCE:LINE: key.path: what was expected`` for one pydantic error dict.

    ``data``: the plain data that was validated; ``root``: its composed YAML
    node tree (None: no line numbers); ``source``: the file name.
    """
    loc = list(err["loc"])
    if err["type"] == "union_tag_invalid":
        loc = loc + ["name"]
    loc = _clean_loc(loc, data)
    kind = _KIND.get(str(loc[-2]), "name") if len(loc) >= 2 else "name"
    desc = describe(err, kind)
    # a value_error raised by a cross-check names its own key path: "key.path: message"
    m = re.match(r"^([A-Za-z_][\w.]*): (.*)$", desc) if err["type"] == "value_error" else None
    if m:
        prefix = [p for p in m.group(1).split(".")]
        loc = (loc + prefix) if loc else prefix
        desc = m.group(2)
    if err["type"] == "extra_forbidden" and loc:
        desc = f"unknown key {str(loc[-1])!r}" + _allowed_keys_hint(loc, data)
    path = ".".join(str(p) for p in loc) or "(top level)"
    return f"{where(source, root, loc)}: {path}: {desc}"


def _allowed_keys_hint(loc, data) -> str:
    """`` (did you mean 'x'? expected one of: ...)`` for an unknown key at ``loc``.

    Empty when the schema walk does not reach a model with properties (a hint only).
    """
    schema = _schema()
    defs = schema.get("$defs", {})

    def resolve(node):
        while isinstance(node, dict) and "$ref" in node:
            node = defs[node["$ref"].split("/")[-1]]
        return node

    node, cur = resolve(schema), data
    for key in loc[:-1]:
        if not isinstance(node, dict):
            return ""
        node = resolve(node.get("properties", {}).get(str(key), {}))
        cur = cur.get(key) if isinstance(cur, dict) else None
        members = node.get("oneOf") or node.get("anyOf")
        if members:                      # a tagged union: the member named by 'name'
            tag = cur.get("name") if isinstance(cur, dict) else None
            mapping = node.get("discriminator", {}).get("mapping", {})
            if tag in mapping:
                node = resolve({"$ref": mapping[tag]})
            else:
                node = next((resolve(m) for m in members if "properties" in resolve(m)), {})
    keys = sorted(node.get("properties", {})) if isinstance(node, dict) else []
    if not keys:
        return ""
    close = difflib.get_close_matches(str(loc[-1]), keys, n=1)
    hint = f"did you mean {close[0]!r}? " if close else ""
    return f" ({hint}expected one of: {', '.join(keys)})"


def line_of(root, loc) -> Optional[int]:
    """1-based line of the YAML node at ``loc`` (or of the deepest existing parent);
    None without a node tree."""
    if root is None:
        return None
    node, key_node, _, found = _node_at(root, loc)
    if found:
        mark = (key_node or node).start_mark
        if node is not None and isinstance(node, yaml.ScalarNode):
            mark = node.start_mark
        return mark.line + 1
    if key_node is not None:
        return key_node.start_mark.line + 1
    return node.start_mark.line + 1 if node is not None else None


def where(source: str, root, loc, fallback_loc=None) -> str:
    """``SOURCE:LINE`` of ``loc`` (or of ``fallback_loc``), or ``SOURCE`` without a line."""
    line = line_of(root, loc)
    if line is None and fallback_loc is not None:
        line = line_of(root, fallback_loc)
    return f"{source}:{line}" if line is not None else source
