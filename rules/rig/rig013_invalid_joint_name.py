"""RIG013 invalid-joint-name."""

from __future__ import annotations

import re
from types import SimpleNamespace

import numpy as np

from rigcheck.engine import MAX_INDICES, Reporter, rule
from rigcheck.model import ERROR, Rig
from rigcheck.words import printable

# C0 and C1 control characters, DEL, and lone UTF-16 surrogates (not valid text).
CONTROL_RE = re.compile("[\x00-\x1f\x7f-\x9f\ud800-\udfff]")
# Formats whose joints may be unnamed: a glTF node name is optional.
OPTIONAL_NAMES = {"gltf", "glb"}
# A USD prim name (an identifier; USD also accepts UTF-8 letters): for RIG013's explanation of a bad token.
_PRIM_NAME_RE = re.compile(r"[^\W\d]\w*")


@rule(
    code="RIG013",
    name="invalid-joint-name",
    target=Rig,
    severity=ERROR,
    summary="empty or ill-formed joint name/path",
    options={"require-names": False},
    messages={
        "empty": "{count:~joint} without a name (first: joint {worst})",
        "whitespace": "{count:~joint name} beginning or ending with white space (first: joint {worst} {name!r})",
        "control": "{count:~joint name} with control characters (first: joint {worst} '{name}', escaped)",
        "path": "{count:~joint path|joint paths} that {verb} not a well-formed prim path "
        "(first: joint {worst} '{path}': {reason})",
    },
)
def invalid_joint_name(rig: Rig, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Checks the joints' names:

    - ``empty``: a joint without a name. glTF node names are optional and many valid
      files leave joints unnamed (Khronos' BrainStem, SimpleSkin), so for glTF this is
      only reported with ``require-names = true``; for formats whose joints are named
      by construction (USD joint paths, BVH, SMD) an empty name is always reported;
    - ``whitespace``: a name that begins or ends with white space;
    - ``control``: a name with control characters (tabs, newlines, NUL, C1 codes) or
      broken UTF-16 (lone surrogates). The report shows such names with backslash
      escapes (``Sp\\x01ine``) so that it stays printable.

    Separators such as ``:`` (``mixamorig:Hips``), ``.``, ``-`` and ``|`` are common and
    accepted in names.

    USD joints are paths: each token of a ``Skeleton``'s ``joints`` must be a prim path, relative
    (``Hips/Spine``) or absolute (``/Root/Hips/Spine``: UsdSkel's topology builds parents from
    path prefixes either way, so an absolute token is schema-valid), and UsdSkel's
    ``Topology.Validate()`` does not check it (an unparsable token silently becomes a root
    joint). Kind ``path`` reports the tokens that are not: empty, the absolute root ``/``, with an
    empty, ``.`` or ``..`` element (``Hips//Spine``, ``Hips/``), naming a property or a variant
    (``Bone.001``, ``Arm{side=L}``), or holding
    characters a prim name cannot (``Upper Arm``, ``mixamorig:Hips``, ``L-Hand``). Such a joint is
    reported once, as a path: the name checks above skip it when its name is the token's last
    element (the name comes from the token). The name checks apply to USD names too (the
    ``jointNames`` when authored, else the tokens' last elements).

    ## Why is this bad?
    Clips, retargeting maps, attachment sockets and engine humanoid definitions find
    joints by name. ``"Hips "`` and ``"Hips"`` look the same in every UI and never
    match; control characters are stripped or mangled differently by each tool
    (and break text formats such as BVH and USD paths on re-export); an unnamed joint
    cannot be targeted by name at all.

    A malformed USD path makes UsdSkel's topology (and any tool that parses it) treat the joint
    as an unconnected root: its rest transform, meant to be local to its parent, is then read in
    skeleton space, and animations, ``skel:joints`` lists and retargeting maps that name the joint
    by path cannot be written at all (``Bone.001`` is a property path to USD).

    ## Example
    A joint named ``"LeftHand\\t"`` (a tab pasted with the name): rename it ``LeftHand``. A USD
    skeleton converted from Blender with ``joints = ["Armature/Bone.001"]``: write
    ``"Armature/Bone_001"``, as usd-wg's converted samples do.

    ## Options
    - ``require-names`` (bool, false): report unnamed joints in glTF files too.
    """
    names = rig.joint_names
    if not names:
        return
    fmt = (report.asset.format if report.asset is not None else "gltf").lower()
    arr = np.array(names, dtype=object)
    as_path = _ill_formed_paths(rig, report)  # USD: reported as a path, not again as a name
    empty = np.flatnonzero((arr == "") & ~as_path)
    if empty.size and (opts.require_names or fmt not in OPTIONAL_NAMES):
        report(
            "empty",
            site=rig.joint_site(int(empty[0])),
            count=int(empty.size),
            worst=int(empty[0]),
            joints=empty,
        )
    ws = np.flatnonzero([x != "" and x != x.strip() and not a for x, a in zip(names, as_path, strict=True)])
    if ws.size:
        w = int(ws[0])
        report(
            "whitespace",
            site=rig.joint_site(w),
            count=int(ws.size),
            worst=w,
            name=names[w],
            joints=ws,
            names=[names[i] for i in ws[:MAX_INDICES]],
        )
    ctl = np.flatnonzero([CONTROL_RE.search(x) is not None and not a for x, a in zip(names, as_path, strict=True)])
    if ctl.size:
        w = int(ctl[0])
        report(
            "control",
            site=rig.joint_site(w),
            count=int(ctl.size),
            worst=w,
            name=escaped(names[w]),
            joints=ctl,
            names=[escaped(names[i]) for i in ctl[:MAX_INDICES]],
        )


def path_problem(tok: str) -> str:
    """Why a USD joint token is no well-formed prim path (the loader decided that it is not)."""
    if tok == "":
        return "empty"
    if tok == "/":
        return "the absolute root path, which names no joint"
    parts = tok.removeprefix("/").split("/")  # an absolute prim path is as valid as a relative one
    if "" in parts:
        return "an empty path element ('//' or a '/' at the end)"
    if any(e in (".", "..") for e in parts):
        return "a '.' or '..' element"
    if "{" in tok or "}" in tok:
        return "a variant selection"
    if CONTROL_RE.search(tok):
        return f"control characters ('{escaped(tok)}', escaped)"
    bad = next((e for e in parts if not _PRIM_NAME_RE.fullmatch(e)), None)
    if bad is not None and "." in bad and _PRIM_NAME_RE.fullmatch(bad.split(".", 1)[0]):
        return f"'{escaped(bad)}' holds a '.', which USD reads as a property separator"
    if bad is not None:
        chars = sorted({c for c in bad if not (c.isalnum() or c == "_")})
        if chars:
            return "characters a prim name cannot hold: " + " ".join(repr(c) for c in chars)
        return f"'{escaped(bad)}' is no prim name (it must not begin with a digit)"
    return "not a prim path"


def _ill_formed_paths(rig: Rig, report: Reporter) -> np.ndarray:
    """``(J,)`` bool: USD joints whose token is ill-formed and whose name comes from it; reports them."""
    n = rig.joint_count
    out = np.zeros(n, bool)
    paths, parents = rig.joint_paths, rig.parent_paths
    if paths is None or parents is None or len(paths) != n or len(parents) != n:
        return out
    bad = np.flatnonzero([p is None for p in parents])
    if not bad.size:
        return out
    w = int(bad[0])
    report(
        "path",
        site=rig.joint_site(w),
        count=int(bad.size),
        verb="is" if bad.size == 1 else "are",
        worst=w,
        path=escaped(paths[w]),
        reason=path_problem(paths[w]),
        joints=bad,
        paths=[escaped(paths[i]) for i in bad[:MAX_INDICES]],
    )
    for i in bad.tolist():
        out[i] = rig.joint_names[i] == paths[i].rsplit("/", 1)[-1]
    return out


def escaped(name: str) -> str:
    """``name`` with control characters, bidi overrides and lone surrogates as backslash escapes (printable,
    UTF-8 safe): ``words.printable``, the escape of every text output."""
    return printable(name)
