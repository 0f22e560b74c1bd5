"""A griffe extension for the docs site: the docstrings' Sphinx roles as inline code.

The package's docstrings cross-reference with Sphinx roles (``:class:`~snake_gym.sim.SnakePoleSim```), which
mkdocstrings shows as typed.  This turns each into inline code of the name it shows (the last part after a
``~``, the whole path otherwise), so the API pages read as the docstrings mean.
"""

from __future__ import annotations

try:
    import griffe
except ImportError:  # roles_as_code is importable without the docs extra
    griffe = None

from snake_gym.cards import roles_as_code  # the cards' rewrite: one definition for the cards and these pages


if griffe is not None:
    class SphinxRoles(griffe.Extension):
        """Rewrite every docstring's Sphinx roles once the object tree is loaded."""

        def on_object(self, *, obj, **kwargs) -> None:
            if obj.docstring is not None:
                obj.docstring.value = roles_as_code(obj.docstring.value)
