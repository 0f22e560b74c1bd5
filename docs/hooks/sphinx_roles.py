"""A griffe extension for the docs site: the docstrings' Sphinx roles as inline code.

The package's docstrings cross-reference with Sphinx roles (``:class:`~snake_gym.sim.SnakePoleSim```), which
mkdocstrings shows as typed.  This turns each into inline code of the name it shows (the last part after a
``~``, the whole path otherwise), so the API pages read as the docstrings mean.
"""

from __future__ import annotations

import re

import griffe

ROLE = re.compile(r":(?:py:)?(?:mod|class|func|meth|attr|data|obj|exc|const):`(~?)([^`]+)`")


def shown(match: re.Match) -> str:
    short, target = match.group(1), match.group(2)
    return f"`{target.rsplit('.', 1)[-1] if short else target}`"


class SphinxRoles(griffe.Extension):
    """Rewrite every docstring's Sphinx roles once the object tree is loaded."""

    def on_object(self, *, obj, **kwargs) -> None:
        if obj.docstring is not None:
            obj.docstring.value = ROLE.sub(shown, obj.docstring.value)
