"""IO010 internal-error."""

from __future__ import annotations

from rigcheck.engine import io_rule
from rigcheck.model import ERROR

DOC = """## What it does
Reports that a rule (or the cross-asset pass) stopped on this file with an exception: a bug in
rigcheck, not in the asset. The message names the rule, the object it was judging and the exception;
``data`` has ``rule`` and ``exception``. The other rules' findings for the file stand, and the run goes
on with the next file: one bad rule never hides the others, and the exit code stays 0/1 (exit 2 is for
usage and configuration errors only).

It is reported whenever a selected rule crashes, whatever ``select`` and ``ignore`` say, and it is an
error at the default ``fail-on``: a gate must not pass a file that was only half checked.

## Why is this bad?
The crashed rule's findings for the file are missing, so the file may hide the very problem that rule
checks. Please report it with the file (see ``SECURITY.md``); ``RIGCHECK_DEBUG=1`` prints the
traceback on stderr.

## Example
A rule raising ``LinAlgError: SVD did not converge`` on matrices the loader let through: one IO010 for
that file and rule, every other rule's diagnostics as usual.

## Options
None.
"""

RULE = io_rule(
    "IO010",
    "internal-error",
    ERROR,
    "a rule stopped on this file with an internal error: its findings are missing",
    DOC,
)
