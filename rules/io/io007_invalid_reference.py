"""IO007 invalid-reference."""

from __future__ import annotations

from rigcheck.engine import io_rule
from rigcheck.model import ERROR

DOC = """## What it does
Reports an index in the document that points at nothing (a node's ``children``, ``mesh``
or ``skin``, a skin's ``joints``, ``skeleton`` or ``inverseBindMatrices``, a primitive's
attribute accessors, an accessor's ``bufferView``, a buffer view's ``buffer``, an animation
channel's ``sampler`` or target ``node``), and data ranges past the end of what they slice:
an accessor past the end of its buffer view, a buffer view past the end of its buffer,
sparse indices beyond the accessor's count, triangle indices beyond the primitive's vertices (those
triangles are left out; USD: ``faceVertexIndices`` beyond the points). The message gives the JSON pointer.

## Why is this bad?
Importers crash or read unrelated bytes. A dangling index is typically left by a tool that
deleted objects without renumbering the references to them.

## Example
``"children": [1, 7]`` in a file with 5 nodes: node 7 does not exist. The reference is
dropped; the rest of the hierarchy is loaded.

## Options
None.
"""

RULE = io_rule(
    "IO007",
    "invalid-reference",
    ERROR,
    "an index or range in the document points at nothing",
    DOC,
)
