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
from .fingerprint import identity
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

    def to_json(self) -> dict[str, Any]:
        return dict(self.__dict__)


@dataclass
class DiffResult:
    old: str
    new: str
    new_diagnostics: list[Diagnostic] = field(default_factory=list)
    fixed: list[Diagnostic] = field(default_factory=list)
    unchanged: list[tuple[Diagnostic, Diagnostic]] = field(default_factory=list)
    images: list[ImageChange] = field(default_factory=list)
    fails_new: bool = False
    notes: list[str] = field(default_factory=list)
    # IO010 on OLD or NEW (a rule crashed): its findings are missing from the comparison, which fails
    internal_errors: list[str] = field(default_factory=list)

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


def _numbered(diags: list[Diagnostic]) -> list[tuple[Any, ...]]:
    """Each diagnostic's ``diagnostic_key`` and its occurrence among those with that key (as
    ``fingerprint.fingerprints`` numbers them): a site reported twice is two diagnostics."""
    seen: dict[tuple[Any, ...], int] = {}
    out = []
    for d in diags:
        k = diagnostic_key(d)
        seen[k] = seen.get(k, 0) + 1
        out.append((k, seen[k] - 1))
    return out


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


def _thumbnails(path: Path, display: str, compiled: Any, folder: Path, prefix: str, size: int) -> dict[str, Path]:
    from .api import load_asset
    from .render import thumbnails

    asset = load_asset(path, display, compiled)
    return {t.name: folder / t.path for t in thumbnails(asset, folder, prefix, size=size)}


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
    crashed = [f"{f.path}: {d.message}" for f in (fo, fn) for d in f.diagnostics if d.code == INTERNAL_ERROR]
    result = DiffResult(old=fo.path, new=fn.path, internal_errors=crashed)
    result.new_diagnostics, result.fixed, result.unchanged = compare_diagnostics(fo.diagnostics, fn.diagnostics)
    resolver = ConfigResolver(overrides, isolated=isolated)
    compiled_new = resolver.compiled_for(new)
    result.fails_new = any(compiled_new.fails(d.severity) for d in result.new_diagnostics)
    if not pictures:
        return result
    try:
        import rigcheck.render  # noqa: F401
    except ImportError:
        result.notes.append("pictures not compared: rigcheck.render is not available")
        return result
    with tempfile.TemporaryDirectory(prefix="rigcheck-diff-") as tmp:
        folder = out_dir if out_dir is not None else Path(tmp)
        ta = _thumbnails(old, display_path(old, cwd), resolver.compiled_for(old), folder / "old", "old", size)
        tb = _thumbnails(new, display_path(new, cwd), compiled_new, folder / "new", "new", size)
        result.images = compare_pictures(ta, tb, out_dir, pixel_threshold, max_changed)
        if out_dir is None:  # the pictures go with the temporary folder: keep the figures only
            for i in result.images:
                i.old = i.new = i.difference = None
    return result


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
        verdict = "DIFFERS" if i.differs else "same"
        lines.append(
            f"  view {i.view}: {verdict} ({i.changed_share:.2%} of pixels changed, mean error {i.mean_error:.4f}, "
            f"max {i.max_error:.3f})" + (f" -> {i.difference}" if i.difference else "")
        )
    lines.extend(f"  note: {n}" for n in result.notes)
    lines.append("  verdict: " + ("FAIL" if result.failed else "pass"))
    return "\n".join(printable(line) for line in lines) + "\n"  # names, paths, messages: one line each


__all__ = ["DiffResult", "ImageChange", "compare_diagnostics", "compare_pictures", "diff_files", "render_text"]
