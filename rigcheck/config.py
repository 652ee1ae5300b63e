"""Configuration: ``[tool.rigcheck]`` in ``pyproject.toml`` or a ``rigcheck.toml``.

The configuration of a file is the nearest ``rigcheck.toml`` (or ``pyproject.toml``
with a ``[tool.rigcheck]`` table) found from the file's folder upward; command-line
options are applied on top. Unknown keys, codes, profiles and options are errors
(``ConfigError``, exit code 2), never silently ignored.
"""

from __future__ import annotations

import fnmatch
import os
import tomllib
from dataclasses import dataclass, field, fields, replace
from pathlib import Path, PurePosixPath
from types import SimpleNamespace
from typing import Any

from .engine import FAMILIES, REGISTRY, Rule, RuleError, load_builtin_rules, make_options, resolve
from .model import SEVERITIES, SEVERITY_RANK

# Profiles set the budget options of SKN002 (max-influences) and RIG009 (max-joints).
PROFILES: dict[str, dict[str, int]] = {
    "rigid": {"max-influences": 1, "max-joints": 256},
    "mobile": {"max-influences": 2, "max-joints": 64},
    "default": {"max-influences": 4, "max-joints": 256},
    "desktop": {"max-influences": 4, "max-joints": 256},
    # Engine presets (see README, "Profiles", for where each number comes from).
    "unity": {"max-influences": 4, "max-joints": 256},
    "unreal": {"max-influences": 12, "max-joints": 65536},
    "godot": {"max-influences": 8, "max-joints": 256},
    "three": {"max-influences": 4, "max-joints": 1024},
}
PROFILE_TARGETS = {"max-influences": "SKN002", "max-joints": "RIG009"}

KEYS = {
    "select",
    "extend-select",
    "ignore",
    "per-file-ignores",
    "severity",
    "profile",
    "loop",
    "rules",
    "max-issues",
    "fail-on",
    "exclude",
    "respect-gitignore",
    "force-exclude",
    "rigs",
    "cache-dir",
}
FAIL_LEVELS = ("error", "warning", "info", "never")


class ConfigError(RuleError):
    """A bad configuration value (exit code 2)."""


@dataclass
class Settings:
    """What one file is linted with."""

    select: list[str] = field(default_factory=lambda: ["ALL"])
    extend_select: list[str] = field(default_factory=list)
    ignore: list[str] = field(default_factory=list)
    per_file_ignores: dict[str, list[str]] = field(default_factory=dict)
    severity: dict[str, str] = field(default_factory=dict)
    profile: str = "default"
    loop: str | list[str] = "auto"
    rules: dict[str, dict[str, Any]] = field(default_factory=dict)
    max_issues: int | None = None
    fail_on: str = "error"
    exclude: list[str] = field(default_factory=list)
    respect_gitignore: bool = True  # folder walks skip what .gitignore ignores
    force_exclude: bool = False  # exclude applies to paths named on the command line too
    rigs: dict[str, list[str]] = field(default_factory=dict)
    root: Path = field(default_factory=Path.cwd)
    source: Path | None = None
    cache_dir: Path | None = None  # the content cache's folder (rigcheck.cache), relative to root


def _check_prefixes(prefixes: list[str], where: str) -> list[str]:
    """Rule codes, code prefixes (``SKN``, ``SKN00``), ``ALL`` or rule names (``non-normalized-weights``),
    as codes and prefixes; anything else is a ConfigError."""
    load_builtin_rules()
    out = []
    for p in prefixes:
        if not isinstance(p, str):
            raise ConfigError(f"{where}: expected rule codes, prefixes or names, got {p!r}")
        up = p.strip().upper()
        if up == "ALL" or up in FAMILIES or any(code.startswith(up) for code in REGISTRY):
            out.append(up)
            continue
        r = resolve(p.strip())
        if r is not None:  # a rule name, as [tool.rigcheck.severity] and [tool.rigcheck.rules] take
            out.append(r.code)
            continue
        raise ConfigError(f"{where}: unknown rule code, prefix or name {p!r} (see `rigcheck rules`)")
    return out


def _bool(value: Any, where: str) -> bool:
    if not isinstance(value, bool):
        raise ConfigError(f"{where}: expected true or false, got {value!r}")
    return value


def _str_list(value: Any, where: str) -> list[str]:
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise ConfigError(f"{where}: expected a list of strings, got {value!r}")
    return list(value)


def parse_table(table: dict[str, Any], where: str, root: Path) -> Settings:
    """Validate a ``[tool.rigcheck]`` table into Settings."""
    if not isinstance(table, dict):
        raise ConfigError(f"{where}: [tool.rigcheck] must be a table")
    unknown = sorted(set(table) - KEYS)
    if unknown:
        raise ConfigError(f"{where}: unknown option(s) {', '.join(unknown)}; known: {', '.join(sorted(KEYS))}")
    s = Settings(root=root)
    if "select" in table:
        s.select = _check_prefixes(_str_list(table["select"], f"{where}: select"), f"{where}: select")
    if "extend-select" in table:
        s.extend_select = _check_prefixes(
            _str_list(table["extend-select"], f"{where}: extend-select"), f"{where}: extend-select"
        )
    if "ignore" in table:
        s.ignore = _check_prefixes(_str_list(table["ignore"], f"{where}: ignore"), f"{where}: ignore")
    if "exclude" in table:
        s.exclude = _str_list(table["exclude"], f"{where}: exclude")
    if "respect-gitignore" in table:
        s.respect_gitignore = _bool(table["respect-gitignore"], f"{where}: respect-gitignore")
    if "force-exclude" in table:
        s.force_exclude = _bool(table["force-exclude"], f"{where}: force-exclude")
    if "cache-dir" in table:
        if not isinstance(table["cache-dir"], str) or not table["cache-dir"].strip():
            raise ConfigError(f"{where}: cache-dir: expected a folder name, got {table['cache-dir']!r}")
        s.cache_dir = root / os.path.expanduser(table["cache-dir"])
    pfi = table.get("per-file-ignores", {})
    if not isinstance(pfi, dict):
        raise ConfigError(f"{where}: per-file-ignores must be a table of glob = [codes]")
    for glob, codes in pfi.items():
        s.per_file_ignores[glob] = _check_prefixes(
            _str_list(codes, f"{where}: per-file-ignores.{glob}"), f"{where}: per-file-ignores"
        )
    sev = table.get("severity", {})
    if not isinstance(sev, dict):
        raise ConfigError(f"{where}: severity must be a table of CODE = level")
    for code, level in sev.items():
        r = resolve(str(code))
        if r is None:
            raise ConfigError(f"{where}: severity: unknown rule {code!r}")
        if level not in SEVERITIES:
            raise ConfigError(f"{where}: severity.{code}: level must be one of {', '.join(SEVERITIES)}, got {level!r}")
        s.severity[r.code] = level
    if "profile" in table:
        s.profile = check_profile(table["profile"], where)
    if "loop" in table:
        s.loop = check_loop(table["loop"], where)
    rules_t = table.get("rules", {})
    if not isinstance(rules_t, dict):
        raise ConfigError(f"{where}: rules must be a table of [tool.rigcheck.rules.<code-or-name>] tables")
    for key, opts in rules_t.items():
        r = resolve(str(key))
        if r is None:
            raise ConfigError(f"{where}: rules.{key}: unknown rule (use a code like SKN001 or a name)")
        if not isinstance(opts, dict):
            raise ConfigError(f"{where}: rules.{key} must be a table of options")
        try:
            make_options(r, opts)
        except RuleError as exc:
            raise ConfigError(f"{where}: rules.{key}: {exc}") from None
        s.rules.setdefault(r.code, {}).update(opts)
    if "max-issues" in table:
        s.max_issues = check_max_issues(table["max-issues"], where)
    if "fail-on" in table:
        s.fail_on = check_fail_on(table["fail-on"], where)
    if "rigs" in table:
        s.rigs = check_rigs(table["rigs"], where)
    return s


def check_profile(value: Any, where: str) -> str:
    if value not in PROFILES:
        raise ConfigError(f"{where}: unknown profile {value!r}; profiles: {', '.join(PROFILES)}")
    return str(value)


def check_loop(value: Any, where: str) -> str | list[str]:
    if value in ("auto", "all", "none"):
        return str(value)
    if isinstance(value, list) and all(isinstance(v, str) for v in value):
        return list(value)
    raise ConfigError(f"{where}: loop must be 'auto', 'all', 'none' or a list of clip-name globs, got {value!r}")


def check_max_issues(value: Any, where: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ConfigError(f"{where}: max-issues must be a positive integer, got {value!r}")
    return value


def check_fail_on(value: Any, where: str) -> str:
    if value not in FAIL_LEVELS:
        raise ConfigError(f"{where}: fail-on must be one of {', '.join(FAIL_LEVELS)}, got {value!r}")
    return str(value)


def check_rigs(value: Any, where: str) -> dict[str, list[str]]:
    """``[tool.rigcheck.rigs]``: group name -> globs (paths relative to the configuration's folder) of
    the files that share one rig (the XAS rules compare every clip of a group with its skinned models)."""
    if not isinstance(value, dict):
        raise ConfigError(f"{where}: rigs must be a table of group = [globs] ([tool.rigcheck.rigs]), got {value!r}")
    out: dict[str, list[str]] = {}
    for name, globs in value.items():
        if not str(name).strip():
            raise ConfigError(f"{where}: rigs: a group needs a non-empty name")
        if isinstance(globs, str):
            globs = [globs]
        if not isinstance(globs, list) or not all(isinstance(g, str) for g in globs):
            raise ConfigError(
                f"{where}: rigs.{name}: expected a list of globs relative to the configuration's folder, got {globs!r}"
            )
        if not globs:
            raise ConfigError(f"{where}: rigs.{name}: a group needs at least one glob")
        for g in globs:
            parts = g.replace("\\", "/").split("/")
            if not g.strip():
                raise ConfigError(f"{where}: rigs.{name}: empty glob")
            if g.startswith(("/", "\\")) or (len(g) > 1 and g[1] == ":"):
                raise ConfigError(f"{where}: rigs.{name}: glob {g!r} must be relative to the configuration's folder")
            if ".." in parts:
                raise ConfigError(f"{where}: rigs.{name}: glob {g!r} leaves the configuration's folder ('..')")
        out[str(name)] = list(globs)
    return out


def rig_groups(settings: Settings, rel_path: str) -> list[str]:
    """The ``[tool.rigcheck.rigs]`` groups whose globs match a file's path relative to the config root."""
    return [name for name, globs in settings.rigs.items() if any(fnmatch.fnmatchcase(rel_path, g) for g in globs)]


def read_config_file(path: Path) -> Settings:
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: cannot read configuration: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: invalid TOML: {exc}") from None
    if path.name == "pyproject.toml":
        table = data.get("tool", {}).get("rigcheck", {})
    else:
        table = data.get("tool", {}).get("rigcheck", data)
    s = parse_table(table, str(path), path.parent)
    s.source = path
    return s


def search_folders(d: Path, ceiling: Path | None = None) -> tuple[Path, ...]:
    """The folders a configuration search climbs from ``d`` (resolved): ``d`` and its parents, up to and
    including ``ceiling`` when ``d`` lies inside it (a tree materialized in a temporary folder is
    searched inside itself only, never in ``$TMPDIR``, ``/tmp`` or ``/``)."""
    chain = (d, *d.parents)
    if ceiling is not None and ceiling in chain:
        return chain[: chain.index(ceiling) + 1]
    return chain


def find_config(start: Path, ceiling: Path | None = None) -> Path | None:
    """The nearest ``rigcheck.toml`` or ``pyproject.toml`` with ``[tool.rigcheck]`` at or above ``start``
    (not above ``ceiling``, resolved, when ``start`` lies inside it).

    A ``pyproject.toml`` that cannot be read or parsed is returned too (reading it then raises the
    ConfigError that names it): whether it holds ``[tool.rigcheck]`` cannot be known, and skipping
    it would silently lose its ``fail-on``."""
    d = start if start.is_dir() else start.parent
    d = d.resolve()
    for folder in search_folders(d, ceiling):
        found = config_in(folder)
        if found is not None:
            return found
    return None


def config_in(folder: Path) -> Path | None:
    """``folder``'s own configuration file, if any (``find_config`` for one folder)."""
    cand = folder / "rigcheck.toml"
    if cand.is_file():
        return cand
    py = folder / "pyproject.toml"
    if py.is_file():
        try:
            data = tomllib.loads(py.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
            return py
        if "rigcheck" in data.get("tool", {}):
            return py
    return None


@dataclass
class Overrides:
    """Command-line options, applied on top of the file configuration."""

    select: list[str] | None = None
    extend_select: list[str] = field(default_factory=list)
    ignore: list[str] = field(default_factory=list)
    profile: str | None = None
    max_issues: int | None = None
    fail_on: str | None = None
    config: Path | None = None
    respect_gitignore: bool | None = None
    force_exclude: bool | None = None

    def apply(self, s: Settings) -> Settings:
        s = replace(s, extend_select=list(s.extend_select), ignore=list(s.ignore))
        if self.select is not None:
            s.select = _check_prefixes(self.select, "--select")
            s.extend_select = []
        s.extend_select += _check_prefixes(self.extend_select, "--extend-select")
        s.ignore += _check_prefixes(self.ignore, "--ignore")
        if self.profile is not None:
            s.profile = check_profile(self.profile, "--profile")
        if self.max_issues is not None:
            s.max_issues = check_max_issues(self.max_issues, "--max-issues")
        if self.fail_on is not None:
            s.fail_on = check_fail_on(self.fail_on, "--fail-on")
        if self.respect_gitignore is not None:
            s.respect_gitignore = self.respect_gitignore
        if self.force_exclude is not None:
            s.force_exclude = self.force_exclude
        return s


@dataclass
class TreeOverrides(Overrides):
    """``Overrides`` for a tree materialized elsewhere (``diff --base``'s old side, in a temporary
    folder): the configuration search stops at ``config_ceiling`` (resolved; never ``$TMPDIR``, ``/tmp``
    or ``/`` above it) and, finding nothing inside it, uses ``config_above`` (None: the defaults)."""

    config_ceiling: Path | None = None
    config_above: Path | None = None

    @classmethod
    def of(cls, ov: Overrides, ceiling: Path, above: Path | None) -> TreeOverrides:
        """``ov``'s options with that ceiling and fallback."""
        options = {f.name: getattr(ov, f.name) for f in fields(Overrides)}
        return cls(**options, config_ceiling=ceiling, config_above=above)


class ConfigResolver:
    """Finds and caches the Settings for each linted file."""

    def __init__(self, overrides: Overrides | None = None, isolated: bool = False) -> None:
        self.overrides = overrides or Overrides()
        self.isolated = isolated
        self._by_source: dict[Path | None, Settings] = {}
        self._by_dir: dict[Path, Path | None] = {}
        self._compiled: dict[tuple[Path | None, tuple[str, ...]], Compiled] = {}

    def source_for(self, path: Path) -> Path | None:
        if self.overrides.config is not None:
            return self.overrides.config
        if self.isolated:
            return None
        d = (path if path.is_dir() else path.parent).resolve()
        if d not in self._by_dir:
            # as find_config, but every folder on the way up is remembered: a walk of many folders
            # reads each folder's configuration once, not once per folder below it
            walked: list[Path] = []
            found = None
            ceiling = getattr(self.overrides, "config_ceiling", None)
            chain = search_folders(d, ceiling)
            for folder in chain:
                if folder in self._by_dir:
                    found = self._by_dir[folder]
                    break
                walked.append(folder)
                found = config_in(folder)
                if found is not None:
                    break
            else:
                if ceiling is not None and chain[-1] == ceiling:
                    found = getattr(self.overrides, "config_above", None)
            for folder in walked:
                self._by_dir[folder] = found
        return self._by_dir[d]

    def settings_for(self, path: Path) -> Settings:
        src = self.source_for(path)
        if src not in self._by_source:
            base = read_config_file(src) if src is not None else Settings()
            self._by_source[src] = self.overrides.apply(base)
        return self._by_source[src]

    def compiled_for(self, path: Path) -> Compiled:
        """The file's Compiled, shared by every file of a configuration whose ``per-file-ignores`` match
        the same globs (the path matters only through them): one per configuration in most runs, not one
        per file (about 13 KB each, kept for the whole run by ``lint_files`` and the cross-asset pass)."""
        s = self.settings_for(path)
        rel = relative_to_root(path, s.root)
        key = (s.source, tuple(glob for glob in s.per_file_ignores if per_file_glob_matches(rel, glob)))
        if key not in self._compiled:
            self._compiled[key] = compile_settings(s, rel)
        return self._compiled[key]


def real_path(path: Path) -> Path:
    """``path`` absolute with its symlinks resolved, as ``Path.resolve()``, but a symlink loop (``a.gltf
    -> a.gltf``) is kept as it stands instead of raising RuntimeError (Python < 3.13): the loader then
    says it cannot read the file."""
    return Path(os.path.realpath(path))


def relative_to_root(path: Path, root: Path) -> str:
    try:
        return PurePosixPath(real_path(path).relative_to(real_path(root))).as_posix()
    except ValueError:
        return path.as_posix()


def _match_len(code: str, prefixes: list[str]) -> int:
    best = -1
    for p in prefixes:
        if p == "ALL":
            best = max(best, 0)
        elif code.startswith(p):
            best = max(best, len(p))
    return best


def is_selected(code: str, select: list[str], ignore: list[str]) -> bool:
    """ruff's rule: the most specific matching prefix wins; a tie goes to ``ignore``."""
    sel = _match_len(code, select)
    if sel < 0:
        return False
    return sel > _match_len(code, ignore)


@dataclass
class Compiled:
    """Settings resolved for one file: the rules to run with their options and severities."""

    rules: list[Rule]
    options: dict[str, SimpleNamespace]
    severities: dict[str, str]
    settings: Settings

    @property
    def codes(self) -> set[str]:
        return {r.code for r in self.rules}

    def fails(self, severity: str) -> bool:
        if self.settings.fail_on == "never":
            return False
        return SEVERITY_RANK[severity] >= SEVERITY_RANK[self.settings.fail_on]


def per_file_glob_matches(rel_path: str, glob: str) -> bool:
    """A ``per-file-ignores`` glob applies to the file: its path relative to the configuration, or its name."""
    return fnmatch.fnmatchcase(rel_path, glob) or fnmatch.fnmatchcase(PurePosixPath(rel_path).name, glob)


def compile_settings(s: Settings, rel_path: str) -> Compiled:
    reg = load_builtin_rules()
    ignore = list(s.ignore)
    for glob, codes in s.per_file_ignores.items():
        if per_file_glob_matches(rel_path, glob):
            ignore += codes
    select = list(s.select) + list(s.extend_select)
    rules = [r for code, r in sorted(reg.items()) if is_selected(code, select, ignore)]
    profile = PROFILES[s.profile]
    options = {}
    for r in rules:
        over = {k: v for k, v in profile.items() if PROFILE_TARGETS[k] == r.code and k in r.options}
        over.update(s.rules.get(r.code, {}))
        options[r.code] = make_options(r, over)
    if "IO005" not in options and "IO005" in reg:  # the loader needs its limits even when IO005 is ignored
        options["IO005"] = make_options(reg["IO005"], s.rules.get("IO005", {}))
    return Compiled(rules, options, dict(s.severity), s)


def is_excluded(rel_path: str, patterns: list[str]) -> bool:
    parts = PurePosixPath(rel_path).parts
    return any(
        fnmatch.fnmatchcase(rel_path, p) or any(fnmatch.fnmatchcase(part, p) for part in parts) for p in patterns
    )


def is_excluded_entry(rel_path: str, name: str, patterns: list[str]) -> bool:
    """An entry met in a folder walk: ``exclude`` matches its path (relative to the configuration's
    folder) or its name. The folders above it were checked on the way down, the walked folder not
    (named on the command line, it is walked, as ruff does; ``force-exclude`` checks it)."""
    return any(fnmatch.fnmatchcase(rel_path, p) or fnmatch.fnmatchcase(name, p) for p in patterns)
