"""IO001 unreadable-asset."""

from __future__ import annotations

from rigcheck.engine import io_rule
from rigcheck.model import ERROR

DOC = """## What it does
Reports a file that cannot be parsed: an empty or truncated GLB, a GLB whose header or chunk
lengths do not match the file, JSON with a syntax error, a document that is not a JSON object,
or properties of the wrong JSON type (a string where an index is expected, a ``translation``
with two numbers or a ``NaN``, an index of ``3.5``). The message names the byte offset, chunk or JSON pointer. A
Git LFS pointer in place of the asset (a clone made without ``git lfs``, or with
``GIT_LFS_SKIP_SMUDGE=1``) is said as such: "is a Git LFS pointer, not the asset (run `git lfs pull`)".

An integer property written as an integral number (``"count": 3.0``, ``"node": 1e0``) is an
integer, as the Khronos glTF-Validator reads it: JavaScript writers cannot tell ``3`` from ``3.0``.
Fractions, ``true``/``false``, NaN and numbers beyond 2^53 are not.

On USD, an attribute UsdSkel reads only with its schema type but authored with another is IO001
too, since UsdSkel then ignores it: a Skeleton's or SkelAnimation's ``joints`` that are not
``token[]``, or a SkelAnimation's ``translations``/``rotations``/``scales`` that are not
``float3[]``/``quatf[]``/``half3[]`` (``quatd[]`` rotations: UsdSkel plays none of the animation's
joint transforms, so none is read).

USD files are read by usd-core in a child process: when usd-core crashes on a file (a segfault in
its crate reader, one of its fatal errors, which abort), that file is one IO001 naming the signal, the
fatal error's message when usd-core printed one, and what was being read, e.g. "the USD library
crashed (SIGSEGV) while reading skinned mesh </Character/Body>: not read" or "the USD library crashed (SIGABRT:
USD fatal error 'Dereferenced an invalid SdfPrimSpec') while checking the layers' composition arcs: not
read"; the other files of the run are read by a new child process. Running out of ``usd-memory-bytes``
or ``usd-timeout-seconds`` there is IO005.

Whatever could still be read is loaded and checked by the other rules.

## Why is this bad?
Engines and importers reject such files outright or, worse, read garbage past the end of a
buffer. A truncated upload or a hand-edited document is usually the cause.

## Example
A GLB cut short by a failed upload: the header declares 162852 bytes but the file has 81426,
so the BIN chunk holding the vertex data ends early. Re-export or re-upload the file.

## Options
None.
"""

RULE = io_rule(
    "IO001",
    "unreadable-asset",
    ERROR,
    "file cannot be parsed (truncated GLB, bad JSON, wrong types)",
    DOC,
)
