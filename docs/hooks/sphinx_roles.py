"""A griffe extension for the docs site: the docstrings' Sphinx roles as inline code.

The package's docstrings cross-reference with Sphinx roles (``:class:`~snake_gym.sim.SnakePoleSim```), which
mkdocstrings shows as typed.  This turns each into inline code of the name it shows (the last part after a
``~``, the whole path otherwise), so the API pages read as the docstrings mean.
"""

from __future__ import annotations

import re

try:
    import griffe
except ImportError:  # scripts/docs_pages.py uses roles_as_code without the docs extra
    griffe = None

ROLE = re.compile(r":(?:py:)?(?:mod|class|func|meth|attr|data|obj|exc|const):`(~?)([^`]+)`")


def shown(match: re.Match) -> str:
    short, target = match.group(1), match.group(2)
    return f"`{target.rsplit('.', 1)[-1] if short else target}`"


def roles_as_code(text: str) -> str:
    """``text`` with each Sphinx role as inline code of the name it shows."""
    return ROLE.sub(shown, text)


if griffe is not None:
    class SphinxRoles(griffe.Extension):
        """Rewrite every docstring's Sphinx roles once the object tree is loaded."""

        def on_object(self, *, obj, **kwargs) -> None:
            if obj.docstring is not None:
                obj.docstring.value = roles_as_code(obj.docstring.value)
