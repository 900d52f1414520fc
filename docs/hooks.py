"""mkdocs hooks for the pages rendered from the package's docstrings.

- The docstrings use a few reStructuredText roles (:class:`X`, :func:`f`); Markdown renders them as
  ':class:' followed by the code, so the role prefix is dropped.
- The docstrings point to the theory manual as ``docs/theory.md`` (its path in the repository); on
  the site that becomes a link to the theory page.
"""

import re

_ROLE = re.compile(r":(?:py:)?(?:class|func|meth|mod|attr|data|exc|obj|const):(?=<code)")
_ROLE_IN_CODE = re.compile(r":(?:py:)?(?:class|func|meth|mod|attr|data|exc|obj|const):`([^`<]+)`")
_THEORY = re.compile(r"\bdocs/theory\.md\b")


def on_page_content(html, page, **kwargs):
    html = _ROLE_IN_CODE.sub(r"\1", _ROLE.sub("", html))
    depth = page.url.count("/") if page.url else 0
    theory = "../" * depth + "theory/"
    return _THEORY.sub(f'<a href="{theory}">the theory manual</a>', html)
