"""IO003 missing-resource."""

from __future__ import annotations

from rigcheck.engine import io_rule
from rigcheck.model import ERROR

DOC = """## What it does
Reports an external buffer or image that does not exist beside the asset, a buffer
without a ``uri`` in a ``.gltf`` file, or a GLB whose buffer 0 has no ``BIN`` chunk. A Git LFS
pointer in place of a buffer, image or USD layer (``git lfs pull`` was not run) is missing data
too, and the message says so.
Accessors stored in a missing buffer are not read, so the meshes, skins and clips that use
them are not checked.

Only what the asset uses is required: a buffer that no bufferView names (directly or as the
``EXT_meshopt_compression`` buffer it decodes from), or an image that no texture shows, is never
read and is not reported, whatever its ``uri`` names (loaders that fetch resources on demand never
open it). Its URI is still checked by IO004.

## Why is this bad?
The asset cannot be displayed: an engine fails to load it or shows it without geometry or
textures. This usually happens when a ``.gltf`` is copied without its ``.bin`` and images.

## Example
``"buffers": [{"uri": "Fox.bin", "byteLength": 160668}]`` with no ``Fox.bin`` in the
folder of ``Fox.gltf``. Copy the file, or export a self-contained ``.glb``.

## Options
None.
"""

RULE = io_rule(
    "IO003",
    "missing-resource",
    ERROR,
    "external buffer or image not found",
    DOC,
)
