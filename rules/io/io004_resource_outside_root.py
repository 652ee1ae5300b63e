"""IO004 resource-outside-root."""

from __future__ import annotations

from rigcheck.engine import io_rule
from rigcheck.model import ERROR

DOC = """## What it does
Reports a buffer or image ``uri`` that is absolute (``/data/a.bin``, ``C:\\a.bin``), remote
or of another scheme (``https://...``, ``file:...``), or that escapes the asset's folder
with ``..``. rigcheck never reads such a resource: the data that depends on it is not
checked.

Containment is judged on the *real* path, every symbolic link resolved: a relative ``uri``
(or a USD sublayer, reference, payload or value-clip asset path) that names a link, or
passes through a linked folder, whose target lies outside the real path of the asset's
folder is reported too ("resolves outside the asset's folder (a link)") and its target is
never opened, even when it does not exist. A link that stays inside the folder is followed
as usual; a dangling one inside is IO003, as is a link loop. The linted file itself, walked or
named (pre-commit names what a pull request adds), is not read when it is a link whose target lies
outside the git work tree it is in (else the configuration's folder or the current folder, else its
own folder): "the file is a symbolic link that resolves outside …".

## Why is this bad?
The asset only works on the machine that exported it, or fetches data from the network
when it is opened. A linter run in CI on untrusted files must not read arbitrary files or
make requests, and a portable asset keeps its resources beside it.

## Example
``"uri": "../../shared/textures/skin.png"`` works in the artist's checkout only. Copy the
resource beside the asset (or in a subfolder) and use a relative ``uri``.

## Options
None.
"""

RULE = io_rule(
    "IO004",
    "resource-outside-root",
    ERROR,
    "URI is absolute, remote or escapes the asset's folder: not read",
    DOC,
)
