"""GitHub Actions workflow commands of the JSON report: one annotation per diagnostic the report lists.

``::error file=PATH,line=N,title=CODE name::message`` (a warning is ``::warning``, an info ``::notice``);
``line`` only when the site has one (a BVH or SMD line, a USD text layer's line), otherwise the annotation
is the file's and the message starts with the site (the JSON pointer or the SdfPath). The runner reads these
lines from the job's output (GitHub's "workflow commands"), so each value is escaped as the Actions toolkit
escapes it: in the message ``%`` → ``%25``, CR → ``%0D``, LF → ``%0A``; in a property also ``:`` → ``%3A`` and
``,`` → ``%2C``; then the other control characters and bidi overrides as ``words.printable`` writes them (the
log viewer would act on an ESC). One diagnostic is always one line, and a name cannot end a property, start
another command or colour the log.
"""

from __future__ import annotations

from typing import Any

from rigcheck.words import printable

from ._common import site_label

COMMANDS = {"error": "error", "warning": "warning", "info": "notice"}


def escape_data(s: str) -> str:
    """A command's message: ``%``, CR, LF as GitHub's toolkit escapes them, other controls printable."""
    return printable(s.replace("%", "%25").replace("\r", "%0D").replace("\n", "%0A"))


def escape_property(s: str) -> str:
    """A command property's value: the message escapes plus ``:`` and ``,``."""
    return escape_data(s).replace(":", "%3A").replace(",", "%2C")


def command(path: str, d: dict[str, Any]) -> str:
    site = d.get("site") or {}
    props = [f"file={escape_property(path)}"]
    if "line" in site:
        props.append(f"line={int(site['line'])}")
    props.append(f"title={escape_property(d['code'] + ' ' + d['name'])}")
    label = site_label(site, line="omit")  # the line property says it
    message = f"{label}: {d['message']}" if label else d["message"]
    return f"::{COMMANDS[d['severity']]} {','.join(props)}::{escape_data(message)}"


def render(report: dict[str, Any]) -> str:
    """One workflow command per listed diagnostic, in report order (errors first in each file)."""
    lines = [command(f["path"], d) for f in report["files"] for d in f["diagnostics"]]
    return "".join(line + "\n" for line in lines)
