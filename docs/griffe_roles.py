"""griffe extension for the API reference: jaxentry's docstrings as mkdocstrings renders them.

The docstrings are Google style with Sphinx cross-reference roles (:class:`~jaxentry.Trajectory`,
:func:`sweep`), which Markdown would show literally. This extension rewrites each role as
an optional autorefs cross-reference: a link where the target is documented on the site,
plain code otherwise (never a warning). Relative names are resolved in the scope of the
docstring's object, as Sphinx does. Module constants are documented by ``#:`` comments
above them (Sphinx's convention, which griffe does not read): they become the
attributes' docstrings. It also gives each public namespace module
(``jaxentry.aero``, ...) the docstring of the private module it re-exports, as
``__doc__ = _impl.__doc__`` does at run time. Loaded by mkdocs.yml (mkdocstrings
``extensions``); it changes nothing in the package.
"""

from __future__ import annotations

import html
import re

import griffe

_ROLE = re.compile(r":(?:py:)?(?:class|func|meth|attr|mod|data|obj|exc|const):`(~?)([^`<>]+)`")


def _resolve(obj: griffe.Object, name: str) -> str:
    """The full path of ``name`` as seen from ``obj`` (``name`` itself if unknown)."""
    name = name.strip().rstrip("()")
    head, _, rest = name.partition(".")
    scope = obj
    while scope is not None:
        try:
            path = scope.resolve(head)
        except (griffe.NameResolutionError, AttributeError, KeyError):
            scope = scope.parent
            continue
        return f"{path}.{rest}" if rest else path
    return name


def _rewrite(obj: griffe.Object, text: str) -> str:
    def ref(match: re.Match) -> str:
        short, name = match.group(1), match.group(2).strip()
        title = name.rsplit(".", 1)[-1] if short else name
        identifier = _resolve(obj, name)
        return (
            f'<autoref identifier="{html.escape(identifier)}" optional>'
            f"<code>{html.escape(title)}</code></autoref>"
        )

    return _ROLE.sub(ref, text)


def _objects(obj: griffe.Object):
    yield obj
    for member in obj.members.values():
        if not member.is_alias:
            yield from _objects(member)


def _comment_docstring(attr: griffe.Object) -> str | None:
    """The ``#:`` comment lines right above an attribute (Sphinx's doc-comment), if any."""
    if not attr.lineno or attr.parent is None:
        return None
    lines = attr.module.lines
    found: list[str] = []
    k = attr.lineno - 2  # the line above the assignment, 0-based
    while k >= 0 and lines[k].strip().startswith("#:"):
        found.insert(0, lines[k].strip()[2:].strip())
        k -= 1
    return "\n".join(found) or None


class SphinxRoles(griffe.Extension):
    """Rewrite Sphinx roles as autorefs; ``#:`` comments as attribute docstrings; copy
    re-exported module docstrings."""

    def on_package(self, *, pkg: griffe.Module, **kwargs) -> None:
        for module in pkg.modules.values():
            impl = module.members.get("_impl")
            if (
                impl is not None
                and impl.is_alias
                and "__doc__ = _impl.__doc__" in (module.source or "")
            ):
                try:
                    doc = impl.final_target.docstring
                except griffe.AliasResolutionError:
                    doc = None
                if doc is not None:
                    module.docstring = griffe.Docstring(doc.value, parent=module)
        for obj in _objects(pkg):
            if obj.is_attribute and obj.docstring is None:
                text = _comment_docstring(obj)
                if text:
                    obj.docstring = griffe.Docstring(text, lineno=obj.lineno, parent=obj)
            if obj.docstring is not None:
                obj.docstring.value = _rewrite(obj, obj.docstring.value)
