"""``rigcheck diff OLD NEW``: what changed between two versions of an asset.

Two parts, both in one ``DiffResult``:

- **Diagnostics**: both files are linted with the configuration that applies to each; a diagnostic is
  identified by ``(code, kind, site)`` — the site's pointer (or SdfPath or line), joint and instance node
  (``site.node``: two nodes instancing one mesh are two diagnostics), not its
  message, whose counts change with the data — and is *new* (only in NEW), *fixed* (only in OLD) or
  *unchanged* (in both; ``changed`` when its message differs, e.g. a different count).
- **Pictures**: the thumbnails of both versions (``rigcheck.render.thumbnails``) are paired by view and
  compared with OpenImageIO (``ImageBufAlgo.compare``): mean and largest pixel error and the share of
  pixels whose difference passes ``pixel_threshold``. A view *differs* when that share passes
  ``max_changed``; a view present in one version only differs too.

It is the CI gate for a pull request that changes an asset: ``failed`` when a new diagnostic is at or
above the fail level of NEW's configuration, or when a view differs. A rule that crashed on either
version (an IO010 diagnostic, listed in ``internal_errors``) makes the comparison unknowable: it fails too.
Both files are linted as named (``force-exclude`` does not leave them out). Files are only read;
pictures are written only into ``out_dir`` when one is given (else a temporary folder that is removed).
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from .config import Overrides
from .engine import INTERNAL_ERROR, Diagnostic
from .fingerprint import identity, numbered
from .reports.text import site_label
from .words import printable

DEFAULT_PIXEL_THRESHOLD = 0.1
"""A pixel has changed when one of its channels differs by more than this (0..1)."""
DEFAULT_MAX_CHANGED = 0.01
"""A view differs when more than this share of its pixels changed."""


def diagnostic_key(d: Diagnostic) -> tuple[Any, ...]:
    """What identifies a diagnostic across versions: ``rigcheck.fingerprint.identity`` (code, kind and
    site, not the message), the identity baselines and SARIF use, so that diff and baselines agree."""
    return identity(d.code, d.site.to_dict(), d.data)


@dataclass
class ImageChange:
    view: str
    old: str | None
    new: str | None
    difference: str | None = None
    mean_error: float = 0.0
    max_error: float = 0.0
    changed_share: float = 0.0
    differs: bool = False
    # "old" / "new": the view of an asset that only that version has (a removed or added asset), not compared
    only: str | None = None

    def to_json(self) -> dict[str, Any]:
        return dict(self.__dict__)


@dataclass
class DiffResult:
    old: str | None  # None: an asset added (folders, git refs)
    new: str | None  # None: an asset removed
    new_diagnostics: list[Diagnostic] = field(default_factory=list)
    fixed: list[Diagnostic] = field(default_factory=list)
    unchanged: list[tuple[Diagnostic, Diagnostic]] = field(default_factory=list)
    images: list[ImageChange] = field(default_factory=list)
    fails_new: bool = False
    notes: list[str] = field(default_factory=list)
    # IO010 on OLD or NEW (a rule crashed): its findings are missing from the comparison, which fails
    internal_errors: list[str] = field(default_factory=list)
    # in a folder or git diff: added, removed, renamed, changed or unchanged (see ``TreeDiff``)
    status: str = "changed"
    similarity: int | None = None  # git's rename score (percent); None for an identical-bytes pairing

    @property
    def changed(self) -> list[tuple[Diagnostic, Diagnostic]]:
        return [(a, b) for a, b in self.unchanged if a.message != b.message]

    @property
    def failed(self) -> bool:
        return self.fails_new or bool(self.internal_errors) or any(i.differs for i in self.images)

    def to_json(self) -> dict[str, Any]:
        return {
            "old": self.old,
            "new": self.new,
            "summary": {
                "added": len(self.new_diagnostics),
                "fixed": len(self.fixed),
                "unchanged": len(self.unchanged),
                "changed": len(self.changed),
                "views": len(self.images),
                "views_differ": sum(i.differs for i in self.images),
                "failed": self.failed,
            },
            "added": [d.to_dict() for d in self.new_diagnostics],
            "fixed": [d.to_dict() for d in self.fixed],
            "changed": [{"old": a.to_dict(), "new": b.to_dict()} for a, b in self.changed],
            "images": [i.to_json() for i in self.images],
            "notes": list(self.notes),
            "internal_errors": list(self.internal_errors),
        }


def _numbered(diags: list[Diagnostic]) -> list[tuple[tuple[Any, ...], int]]:
    """Each diagnostic's ``diagnostic_key`` and its occurrence among those with that key
    (``fingerprint.numbered``, as ``fingerprints`` numbers them): a site reported twice is two diagnostics."""
    return numbered(diagnostic_key(d) for d in diags)


def compare_diagnostics(old: list[Diagnostic], new: list[Diagnostic]) -> tuple[list, list, list]:
    """``(new, fixed, unchanged pairs)`` by ``diagnostic_key`` and occurrence, each in its report's order."""
    old_by = dict(zip(_numbered(old), old, strict=True))
    new_keys = _numbered(new)
    new_set = set(new_keys)
    added = [d for k, d in zip(new_keys, new, strict=True) if k not in old_by]
    fixed = [d for k, d in old_by.items() if k not in new_set]
    same = [(old_by[k], d) for k, d in zip(new_keys, new, strict=True) if k in old_by]
    return added, fixed, same


def compare_pictures(
    old: dict[str, Path],
    new: dict[str, Path],
    out_dir: Path | None,
    pixel_threshold: float = DEFAULT_PIXEL_THRESHOLD,
    max_changed: float = DEFAULT_MAX_CHANGED,
) -> list[ImageChange]:
    """Pair two sets of PNGs by view name and compare them with OpenImageIO.

    Where both exist and have the same size, ``ImageBufAlgo.compare`` gives the mean and largest
    error and the number of pixels over ``pixel_threshold``; with ``out_dir``, a difference picture
    (``|old - new|``, brightened 4x) is written there as ``<view>-diff.png``. Different sizes, or a view
    in one version only, differ outright.
    """
    import OpenImageIO as oiio

    out: list[ImageChange] = []
    for view in sorted(set(old) | set(new)):
        a, b = old.get(view), new.get(view)
        ch = ImageChange(view, str(a) if a else None, str(b) if b else None)
        if a is None or b is None:
            ch.differs, ch.changed_share = True, 1.0
            out.append(ch)
            continue
        A, B = oiio.ImageBuf(str(a)), oiio.ImageBuf(str(b))
        sa, sb = A.spec(), B.spec()
        if (sa.width, sa.height, sa.nchannels) != (sb.width, sb.height, sb.nchannels):
            ch.differs, ch.changed_share, ch.mean_error, ch.max_error = True, 1.0, 1.0, 1.0
            out.append(ch)
            continue
        cmp = oiio.ImageBufAlgo.compare(A, B, pixel_threshold, pixel_threshold)
        pixels = max(1, sa.width * sa.height)
        ch.mean_error = float(cmp.meanerror)
        ch.max_error = float(cmp.maxerror)
        ch.changed_share = float(cmp.nfail) / pixels
        ch.differs = ch.changed_share > max_changed
        if out_dir is not None and ch.max_error > 0:
            d = oiio.ImageBufAlgo.absdiff(A, B)
            d = oiio.ImageBufAlgo.mul(d, 4.0)
            d = oiio.ImageBufAlgo.clamp(d, 0.0, 1.0)
            path = out_dir / f"{view}-diff.png"
            out_dir.mkdir(parents=True, exist_ok=True)
            d.set_write_format(oiio.UINT8)
            d.write(str(path))
            ch.difference = str(path)
        out.append(ch)
    return out


def _load_for_pictures(path: Path, display: str, resolver: Any) -> Any | None:
    """The asset to render, or None when it is a link out of the tree (lint reports IO004; never read)."""
    from .api import link_outside, load_asset

    if link_outside(path, resolver) is not None:
        return None
    return load_asset(path, display, resolver.compiled_for(path))


def render_pair(
    old: Path | None,
    new: Path | None,
    old_display: str,
    new_display: str,
    resolver_old: Any,
    resolver_new: Any,
    folder: Path,
    size: int,
    pixel_threshold: float = DEFAULT_PIXEL_THRESHOLD,
    max_changed: float = DEFAULT_MAX_CHANGED,
    notes: list[str] | None = None,
) -> list[ImageChange]:
    """Render both versions (either may be None: an added or removed asset) into ``folder/old`` and
    ``folder/new`` with the **same cameras**: each version's framing (``render.measure_framing``: the rest
    pose, the sampled clip poses, ...) is measured, the two are joined (``Framing.union``) and both are
    drawn with it, so that an unchanged pose gives an unchanged picture however far the other version
    reaches. Both present: the views are compared (``compare_pictures``, differences in ``folder``); one
    present: its views are listed, not compared (they differ from nothing, and do not fail the diff)."""
    from .render import measure_framing, thumbnails
    from .words import printable

    errs: list[str] = []
    assets = [
        _load_for_pictures(p, d, r) if p is not None else None
        for p, d, r in ((old, old_display, resolver_old), (new, new_display, resolver_new))
    ]
    framing = None
    for a in assets:
        if a is not None:
            f = measure_framing(a, errors=errs)
            framing = f if framing is None else framing.union(f)
    made: list[dict[str, Path]] = []
    for a, side in zip(assets, ("old", "new"), strict=True):
        if a is None:
            made.append({})
            continue
        ts = thumbnails(a, folder / side, side, size=size, framing=framing, errors=errs)
        made.append({t.name: folder / side / t.path for t in ts})
    if notes is not None:
        name = new_display if new is not None else old_display
        notes.extend(printable(f"{name}: {e}") for e in dict.fromkeys(errs))  # measured, then drawn: once
    if old is not None and new is not None:
        return compare_pictures(made[0], made[1], folder, pixel_threshold, max_changed)
    only = made[0] if old is not None else made[1]
    side = "old" if old is not None else "new"
    return [
        ImageChange(v, str(p) if old is not None else None, str(p) if new is not None else None, only=side)
        for v, p in sorted(only.items())
    ]


def diff_files(
    old: Path,
    new: Path,
    overrides: Overrides | None = None,
    isolated: bool = False,
    out_dir: Path | None = None,
    pictures: bool = True,
    size: int = 256,
    pixel_threshold: float = DEFAULT_PIXEL_THRESHOLD,
    max_changed: float = DEFAULT_MAX_CHANGED,
) -> DiffResult:
    """Lint both versions and compare their diagnostics and (``pictures``) their thumbnails."""
    from .api import UsageError, display_path, lint_files
    from .config import ConfigResolver
    from .resources import is_resource

    for p in (old, new):
        if is_resource(Path(p)):  # lint_files would lint the assets that reference it instead
            raise UsageError(f"{p}: a resource file, not an asset: diff the .gltf/.glb that uses it")
    cwd = Path.cwd()
    overrides = replace(overrides or Overrides(), force_exclude=False)  # two files named: both are compared
    res_old = lint_files([old], base=cwd, overrides=overrides, isolated=isolated)
    res_new = lint_files([new], base=cwd, overrides=overrides, isolated=isolated)
    fo, fn = res_old.files[0], res_new.files[0]
    resolver = ConfigResolver(overrides, isolated=isolated)
    result = _compare_results(fo, fn, resolver.compiled_for(new))
    if not pictures:
        return result
    try:
        import rigcheck.render  # noqa: F401
    except ImportError:
        result.notes.append("pictures not compared: rigcheck.render is not available")
        return result
    with tempfile.TemporaryDirectory(prefix="rigcheck-diff-") as tmp:
        folder = out_dir if out_dir is not None else Path(tmp)
        do, dn = display_path(old, cwd), display_path(new, cwd)
        result.images = render_pair(
            old, new, do, dn, resolver, resolver, folder, size, pixel_threshold, max_changed, result.notes
        )
        if out_dir is None:  # the pictures go with the temporary folder: keep the figures only
            for i in result.images:
                i.old = i.new = i.difference = None
    return result


def _compare_results(fo: Any, fn: Any, compiled_new: Any, status: str = "changed") -> DiffResult:
    """The diagnostics of two ``FileResult`` (either None: an added or removed asset) compared."""
    crashed = [f"{f.path}: {d.message}" for f in (fo, fn) if f is not None for d in f.diagnostics
               if d.code == INTERNAL_ERROR]  # fmt: skip
    result = DiffResult(
        old=fo.path if fo is not None else None, new=fn.path if fn is not None else None, internal_errors=crashed
    )
    result.status = status
    result.new_diagnostics, result.fixed, result.unchanged = compare_diagnostics(
        fo.diagnostics if fo is not None else [], fn.diagnostics if fn is not None else []
    )
    if compiled_new is not None:
        result.fails_new = any(compiled_new.fails(d.severity) for d in result.new_diagnostics)
    return result


STATUSES = ("added", "removed", "renamed", "changed", "unchanged")


@dataclass
class TreeDiff:
    """A folder or git-ref comparison: one ``DiffResult`` per asset, with its ``status``.

    ``mode`` is ``folders`` (``old``/``new``: the two folders) or ``git`` (``old``: the ref, ``new``: the
    working tree's paths). It fails when any asset's comparison fails (a new failing diagnostic, a
    differing view of an asset present in both versions, a rule that crashed)."""

    mode: str
    old: str
    new: str
    assets: list[DiffResult] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    @property
    def failed(self) -> bool:
        return any(a.failed for a in self.assets)

    def to_json(self) -> dict[str, Any]:
        per = [a.to_json() for a in self.assets]
        counts = {k: sum(a.status == k for a in self.assets) for k in STATUSES}
        keys = ("added", "fixed", "unchanged", "changed", "views", "views_differ")
        return {
            "mode": self.mode,
            "old": self.old,
            "new": self.new,
            "summary": {
                "assets": len(self.assets),
                **{f"assets_{k}": n for k, n in counts.items()},
                **{k: sum(p["summary"][k] for p in per) for k in keys},
                "assets_failed": sum(p["summary"]["failed"] for p in per),
                "failed": self.failed,
            },
            "assets": [
                {"status": a.status, "similarity": a.similarity, **p} for a, p in zip(self.assets, per, strict=True)
            ],
            "notes": list(self.notes),
        }


def content_digest(path: Path) -> str:
    """SHA-256 of an asset's bytes and of every file its glTF ``uri``s reference (``resources.references``,
    by content, in order; a missing one counts as missing): equal digests, equal assets."""
    import hashlib

    from .resources import references

    h = hashlib.sha256()
    for p in [path, *references(path)]:
        try:
            with open(p, "rb") as fh:
                h.update(hashlib.file_digest(fh, "sha256").digest())
        except OSError:
            h.update(b"missing")
    return h.hexdigest()


@dataclass
class Pair:
    """One asset of a tree comparison: its status and its path (relative, ``/``) in each version."""

    status: str
    old: str | None
    new: str | None
    similarity: int | None = None


def pair_by_content(old: dict[str, Path], new: dict[str, Path], digests: dict[Path, str] | None = None) -> list[Pair]:
    """Pair two versions' assets (relative name -> path): the same name is ``changed`` or ``unchanged``
    (``content_digest``); a name only in OLD and one only in NEW with equal digests are ``renamed``
    (names sorted, each used once; no pairing by similarity); the rest ``removed`` / ``added``."""
    dig = digests if digests is not None else {}

    def d(p: Path) -> str:
        if p not in dig:
            dig[p] = content_digest(p)
        return dig[p]

    pairs = [Pair("unchanged" if d(old[n]) == d(new[n]) else "changed", n, n) for n in sorted(set(old) & set(new))]
    gone = sorted(set(old) - set(new))
    came = sorted(set(new) - set(old))
    by_digest: dict[str, list[str]] = {}
    for n in came:
        by_digest.setdefault(d(new[n]), []).append(n)
    for n in gone:
        twins = by_digest.get(d(old[n]))
        if twins:
            pairs.append(Pair("renamed", n, twins.pop(0)))
        else:
            pairs.append(Pair("removed", n, None))
    matched = {p.new for p in pairs if p.status == "renamed"}
    pairs += [Pair("added", None, n) for n in came if n not in matched]
    return sorted(pairs, key=lambda p: (p.new or p.old or "", p.old or ""))


def compare_tree(
    mode: str,
    old_label: str,
    new_label: str,
    pairs: list[Pair],
    old_files: dict[str, Path],
    new_files: dict[str, Path],
    old_results: dict[str, Any],
    new_results: dict[str, Any],
    resolver_old: Any,
    resolver_new: Any,
    out_dir: Path | None = None,
    pictures: bool = True,
    size: int = 256,
    pixel_threshold: float = DEFAULT_PIXEL_THRESHOLD,
    max_changed: float = DEFAULT_MAX_CHANGED,
) -> TreeDiff:
    """Compare each pair's diagnostics (``FileResult`` by relative name) and, for every asset that is
    not ``unchanged`` nor renamed with identical bytes, its pictures (``render_pair``) in
    ``out_dir/<n>-<name>/`` (else a temporary folder that is removed)."""
    from .api import thumb_prefix

    tree = TreeDiff(mode, old_label, new_label)
    with tempfile.TemporaryDirectory(prefix="rigcheck-diff-") as tmp:
        base = out_dir if out_dir is not None else Path(tmp)
        for i, pair in enumerate(pairs):
            fo = old_results.get(pair.old) if pair.old is not None else None
            fn = new_results.get(pair.new) if pair.new is not None else None
            if (pair.old is not None and fo is None) or (pair.new is not None and fn is None):
                tree.notes.append(f"{pair.new or pair.old}: not linted (left out by the configuration)")
                continue
            compiled = resolver_new.compiled_for(new_files[pair.new]) if pair.new is not None else None
            res = _compare_results(fo, fn, compiled, pair.status)
            res.similarity = pair.similarity
            same_bytes = pair.status == "unchanged" or (pair.status == "renamed" and pair.similarity is None)
            if pictures and not same_bytes:
                name = pair.new or pair.old or "asset"
                folder = base / thumb_prefix(i, len(pairs), Path(name))
                res.images = render_pair(
                    old_files.get(pair.old) if pair.old is not None else None,
                    new_files.get(pair.new) if pair.new is not None else None,
                    res.old or "",
                    res.new or "",
                    resolver_old,
                    resolver_new,
                    folder,
                    size,
                    pixel_threshold,
                    max_changed,
                    res.notes,
                )
                if out_dir is None:
                    for im in res.images:
                        im.old = im.new = im.difference = None
            tree.assets.append(res)
    return tree


def _lint_side(files: list[Path], base: Path, overrides: Overrides, isolated: bool) -> tuple[dict[str, Any], Any]:
    """Lint ``files`` (the cross-asset pass sees them all) with paths relative to ``base``."""
    from .api import lint_files
    from .config import ConfigResolver

    if not files:
        return {}, ConfigResolver(overrides, isolated=isolated)
    res = lint_files(files, base=base, overrides=overrides, isolated=isolated, allow_empty=True)
    return {f.path: f for f in res.files}, ConfigResolver(overrides, isolated=isolated)


def diff_folders(
    old_dir: Path,
    new_dir: Path,
    overrides: Overrides | None = None,
    isolated: bool = False,
    out_dir: Path | None = None,
    pictures: bool = True,
    size: int = 256,
    pixel_threshold: float = DEFAULT_PIXEL_THRESHOLD,
    max_changed: float = DEFAULT_MAX_CHANGED,
) -> TreeDiff:
    """``rigcheck diff OLD_DIR NEW_DIR``: each folder walked as ``rigcheck lint`` walks it
    (``api.collect``: exclude, .gitignore), assets paired by their path relative to their folder
    (``pair_by_content``), each version linted as a whole (the cross-asset pass sees its folder)."""
    from .api import collect, display_path
    from .config import ConfigResolver

    ov = overrides or Overrides()
    sides = []
    for top in (old_dir, new_dir):
        found = collect([top], ConfigResolver(ov, isolated=isolated))
        files = {display_path(p, top): p for p in found.files}
        results, resolver = _lint_side(list(files.values()), top, replace(ov, force_exclude=False), isolated)
        sides.append((files, results, resolver))
    (fo, ro, rso), (fn, rn, rsn) = sides
    pairs = pair_by_content(fo, fn)
    return compare_tree(
        "folders", display_path(old_dir, Path.cwd()), display_path(new_dir, Path.cwd()), pairs, fo, fn, ro, rn,
        rso, rsn, out_dir, pictures, size, pixel_threshold, max_changed,
    )  # fmt: skip


def render_text(result: DiffResult) -> str:
    """The comparison as text; asset strings escaped by ``words.printable`` (the JSON keeps them)."""
    lines = [f"rigcheck diff {result.old} -> {result.new}"]
    s = result.to_json()["summary"]
    lines.append(
        f"  diagnostics: {s['added']} new, {s['fixed']} fixed, {s['unchanged']} unchanged "
        f"({s['changed']} with a new message)"
    )
    for d in result.new_diagnostics:
        lines.append(f"  + {d.code} [{d.severity[0].upper()}] {site_label(d.site.to_dict())}: {d.message}")
    for d in result.fixed:
        lines.append(f"  - {d.code} [{d.severity[0].upper()}] {site_label(d.site.to_dict())}: {d.message}")
    for a, b in result.changed:
        lines.append(f"  ~ {b.code} {site_label(b.site.to_dict())}: {a.message} -> {b.message}")
    for i in result.images:
        if i.only is not None:
            where = i.old if i.only == "old" else i.new
            lines.append(f"  view {i.view}: {i.only} version only (not compared)" + (f" -> {where}" if where else ""))
            continue
        verdict = "DIFFERS" if i.differs else "same"
        lines.append(
            f"  view {i.view}: {verdict} ({i.changed_share:.2%} of pixels changed, mean error {i.mean_error:.4f}, "
            f"max {i.max_error:.3f})" + (f" -> {i.difference}" if i.difference else "")
        )
    lines.extend(f"  note: {n}" for n in result.notes)
    lines.append("  verdict: " + ("FAIL" if result.failed else "pass"))
    return "\n".join(printable(line) for line in lines) + "\n"  # names, paths, messages: one line each


def render_tree_text(tree: TreeDiff) -> str:
    """A folder or git comparison as text: a line per asset that is not unchanged (and any unchanged one
    whose diagnostics moved), then its diagnostic and view lines as ``render_text`` writes them."""
    s = tree.to_json()["summary"]
    lines = [
        f"rigcheck diff {tree.old} -> {tree.new}",
        "  assets: " + ", ".join(f"{s['assets_' + k]} {k}" for k in STATUSES),
        f"  diagnostics: {s['added']} new, {s['fixed']} fixed, {s['changed']} with a new message; "
        f"views: {s['views_differ']} of {s['views']} differ",
    ]
    for a in tree.assets:
        moved = a.new_diagnostics or a.fixed or a.changed or a.internal_errors
        if a.status == "unchanged" and not moved:
            continue
        name = a.new if a.status != "removed" else a.old
        if a.status == "renamed":
            name = f"{a.old} -> {a.new}" + (f" ({a.similarity}% similar)" if a.similarity is not None else "")
        lines.append(f"{a.status.upper()} {name}" + ("  FAIL" if a.failed else ""))
        body = render_text(a).splitlines()[1:-1]  # without its title and verdict
        lines.extend("  " + line for line in body)
    lines.extend(f"  note: {n}" for n in tree.notes)
    lines.append("  verdict: " + ("FAIL" if tree.failed else "pass"))
    return "\n".join(printable(line) for line in lines) + "\n"


__all__ = [
    "DiffResult",
    "ImageChange",
    "Pair",
    "TreeDiff",
    "compare_diagnostics",
    "compare_pictures",
    "compare_tree",
    "content_digest",
    "diff_files",
    "diff_folders",
    "pair_by_content",
    "render_pair",
    "render_text",
    "render_tree_text",
]
