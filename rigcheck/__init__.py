"""rigcheck: lint rigs, skins and clips in glTF and USD assets.

``rigcheck.lint(["assets/"], select=["SKN"], profile="mobile")`` returns a ``LintResult``
(``.diagnostics``, ``.exit_code()``, ``.to_json()``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

if TYPE_CHECKING:
    from .api import LintResult


def lint(paths: Any, **options: Any) -> LintResult:
    """Lint files, folders or globs; see ``rigcheck.api.lint`` for the options."""
    from .api import lint as _lint

    return _lint(paths, **options)


def _usdvalidation_plugin_hook() -> None:
    """USD loads rigcheck's UsdValidation plugin (``rigcheck/usdvalidation/plugInfo.json``, a Python
    plugin named ``rigcheck``) with ``import rigcheck``: register the validators then. Does nothing
    (and imports no ``pxr``) unless the plugin is on ``PXR_PLUGINPATH_NAME`` or ``pxr.Plug`` is loaded."""
    import os
    import sys

    if "pxr.Plug" not in sys.modules and not os.environ.get("PXR_PLUGINPATH_NAME"):
        return  # the common case: not even the plugin module is imported (start-up time of every run)
    from .usdvalidation import plugin_requested, register

    if plugin_requested():
        try:
            register()
        except Exception:  # never break ``import rigcheck``; the validators are then just missing
            pass


_usdvalidation_plugin_hook()
