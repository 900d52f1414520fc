"""mkdocs hook: the package's docstrings use a few reStructuredText roles (:class:`X`, :func:`f`);
Markdown renders them as ':class:' followed by the code, so the role prefix is dropped here."""

import re

_ROLE = re.compile(r":(?:py:)?(?:class|func|meth|mod|attr|data|exc|obj|const):(?=<code)")


_ROLE_IN_CODE = re.compile(r":(?:py:)?(?:class|func|meth|mod|attr|data|exc|obj|const):`([^`<]+)`")


def on_page_content(html, **kwargs):
    return _ROLE_IN_CODE.sub(r"\1", _ROLE.sub("", html))
