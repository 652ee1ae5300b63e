"""IO008 untracked-resource."""

from __future__ import annotations

from rigcheck.engine import io_rule
from rigcheck.model import WARNING

DOC = """## What it does
Inside a git work tree, reports a file the asset references that git does not track: a glTF
external buffer (``buffers[].uri``) or image (``images[].uri``), a USD sublayer, reference,
payload or value clip. Untracked and ignored files are both reported; for an ignored one the
message names the ignore file, line and pattern that hide it. The resource path in the message
is relative to the work tree's top level.

Git is asked once per work tree and run (``git ls-files``), after the asset is loaded and before
the rules run. Nothing is reported when ``git`` is not on ``PATH``, when the asset is not inside
a work tree, or when git cannot list the work tree. Linting only the files staged for a commit
(pre-commit), a resource that is on disk but not added is reported even though the asset is.

## Why is this bad?
The asset works on the machine that made it and breaks everywhere else: the next clone (a
colleague, CI, the build farm) has the ``.gltf`` but not its ``.bin`` or textures. A broad
``.gitignore`` pattern (``*.bin``, ``build/``) is the usual cause, or a new texture never added.

## Example
``hero.gltf`` is committed, ``hero.bin`` is matched by ``*.bin`` in ``.gitignore``: ``IO008
buffer file 'hero.bin' (assets/hero.bin) is not tracked by git (ignored by .gitignore:1 '*.bin')``.
``git add -f assets/hero.bin`` (or fix the pattern) and commit it; store large files with Git LFS.

## Options
None.
"""

RULE = io_rule(
    "IO008",
    "untracked-resource",
    WARNING,
    "a referenced file git does not track: a clone will not have it",
    DOC,
)
