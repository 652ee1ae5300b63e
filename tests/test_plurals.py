"""Plurals everywhere (issue 9, item 25): no human output reads "1 joints".

Rule messages are rendered from every template with every field = 1 and searched for a count of one
before a plural noun; the modules that write loader messages, ``inspect``, ``diff`` and the reports are
searched for a count written straight before a plural noun in an f-string (the same pattern), so a new
message cannot bring the bare form back; targeted tests check the loader messages that were fixed.
"""

from __future__ import annotations

import re
import string
from pathlib import Path

import pytest

from rigcheck.engine import FORMATTER, load_builtin_rules

ROOT = Path(__file__).resolve().parents[1]

# Plural nouns of rigcheck's output (words.plural's irregular ones included; not those that read as a
# verb after a singular noun: "1 channel targets a name").
NOUNS = (
    "joints keys channels vertices nodes bytes slots trees matrices samples elements names values triangles "
    "points entries layers files assets skins meshes clips rigs frames paths accessors buffers images samplers "
    "components influences prims diagnostics issues errors warnings keyframes animations seconds pixels "
    "thumbnails roots bones sets tokens references rules codes lines characters primitives scenes textures "
    "materials indices weights outputs steps poses objects instances members pairs pops numbers"
).split()
STOP = {
    "of",
    "with",
    "in",
    "on",
    "for",
    "and",
    "but",
    "that",
    "to",
    "from",
    "at",
    "by",
    "as",
    "is",
    "are",
    "has",
    "have",
}
# Words that may stand between a count and its noun: adjectives ("1 root joints", "1 separate node trees").
BETWEEN = r"(?:(?!(?:" + "|".join(sorted(STOP)) + r")\b)[a-z-]+ )"
# A count of one ("1 of 1" too), then up to two such words, then a plural noun.
ONE_PLURAL = re.compile(r"(?<![\w.])1 (?:of 1 )?" + BETWEEN + "{0,2}(?:" + "|".join(NOUNS) + r")\b")
# Fields that hold words, not counts ("{storage} weights": "unorm8 weights").
WORD_FIELDS = {"storage"}


def fields_of(template: str) -> list[str]:
    out = []
    for _, name, _, _ in string.Formatter().parse(template):
        if name:
            out.append(name.split(".")[0].split("[")[0].split("!")[0])
    return out


def test_the_pattern_sees_the_bare_forms():
    for bad in ("1 joints", "1 of 1 joints", "1 root joints", "all 1 keys", "1 separate node trees", "(1 bytes)"):
        assert ONE_PLURAL.search(bad), bad
    for good in ("1 joint", "1 of 3 joints", "1 channel targets a name", "1 byte of keys", "1.5 joints", "11 keys"):
        assert not ONE_PLURAL.search(good), good


def test_no_rule_message_reads_one_before_a_plural():
    rules = load_builtin_rules()
    bad = []
    rendered = 0
    for code, r in sorted(rules.items()):
        for kind, template in r.messages.items():
            message = FORMATTER.format(template, **{f: "x" if f in WORD_FIELDS else 1 for f in fields_of(template)})
            rendered += 1
            if ONE_PLURAL.search(message):
                bad.append(f"{code} {kind}: {message}")
    assert rendered > 60  # every template of every rule was rendered
    assert bad == []


@pytest.mark.parametrize(
    ("template", "n", "expected"),
    [
        ("{count} of {total:~joint} unused", 1, "1 of 1 joint unused"),
        ("{count} of {total:~channel} never {count:=changes|change}", 1, "1 of 1 channel never changes"),
        ("{count} of {total:~channel} never {count:=changes|change}", 2, "2 of 2 channels never change"),
        ("{count:=vertex}", 3, "vertices"),
    ],
)
def test_word_spec_agrees_with_a_count_written_elsewhere(template, n, expected):
    assert FORMATTER.format(template, count=n, total=n) == expected


# Every module whose f-strings can be human output: loader messages, inspect, diff, reports, the CLI, rules.
OUTPUT_MODULES = [
    *sorted((ROOT / "rigcheck").rglob("*.py")),
    *sorted((ROOT / "reports").glob("*.py")),
    *sorted((ROOT / "rules").rglob("*.py")),
]
# Fields that hold words, not counts, before a plural noun in the source.
WORD_EXPRESSIONS = {"{name} files", "{np.dtype(dtype).name} values", "{storage} weights"}
# In an f-string: a replacement field (a count) straight before a plural noun, with up to two words between.
FIELD_PLURAL = re.compile(r"\{(?!plural\(|word\()[^{}:!]+\} " + BETWEEN + "{0,2}(?:" + "|".join(NOUNS) + r")\b")


def test_no_output_module_writes_a_bare_count_before_a_plural():
    bad = []
    for path in OUTPUT_MODULES:
        for lineno, line in enumerate(path.read_text().splitlines(), 1):
            if not re.search(r"""\bf["']""", line) and not line.lstrip().startswith(('"', "'")):
                continue
            for m in FIELD_PLURAL.finditer(line):
                if m.group(0) not in WORD_EXPRESSIONS:
                    bad.append(f"{path.relative_to(ROOT)}:{lineno}: {m.group(0)}")
    assert bad == []


# -- loader messages with a count of one ---------------------------------------------------------------


def issue_messages(path: Path) -> list[str]:
    from rigcheck.loaders import load

    return [i.message for i in load(path, path.name, None).issues]


def test_gltf_loader_messages_of_one(tmp_path):
    from rigcheck.testing.gltf_builder import skinned_chain

    # a skin of 2 joints whose inverse bind matrices hold 1; a node naming skin 5 in a file of 1 skin
    b, parts = skinned_chain(joints=1)
    skin = b.doc["skins"][parts["skin"]]
    b.doc["nodes"].append({"name": "tip"})
    b.doc["nodes"][skin["joints"][0]].setdefault("children", []).append(len(b.doc["nodes"]) - 1)
    skin["joints"].append(len(b.doc["nodes"]) - 1)
    mesh_node = next(n for n in b.doc["nodes"] if "skin" in n)
    b.doc["nodes"].append({"name": "extra", "mesh": mesh_node["mesh"], "skin": 5})
    b.doc["scenes"][0]["nodes"].append(len(b.doc["nodes"]) - 1)
    messages = issue_messages(b.write(tmp_path / "one.gltf"))
    assert any(m.endswith("holds 1 matrix for 2 joints") for m in messages), messages
    assert "skin 5 does not exist (the file has 1 skin)" in messages, messages
    assert not any(ONE_PLURAL.search(m) for m in messages), messages


def test_glb_loader_one_trailing_byte(tmp_path):
    import struct

    from rigcheck.testing.gltf_builder import skinned_chain

    b, _ = skinned_chain()
    data = bytearray(b.write(tmp_path / "a.glb").read_bytes()) + b"\0"
    struct.pack_into("<I", data, 8, len(data))
    (tmp_path / "a.glb").write_bytes(bytes(data))
    messages = issue_messages(tmp_path / "a.glb")
    assert len(messages) == 1 and messages[0].startswith("1 trailing byte at byte "), messages


def test_usd_loader_messages_of_one(tmp_path):
    pytest.importorskip("pxr")
    from rigcheck.testing.cases.usd import usd_chain

    p = tmp_path / "one.usda"
    p.write_text(usd_chain(joint_names=["Hips"]))
    messages = issue_messages(p)
    assert "jointNames has 1 name for 3 joints: the joint paths name them instead" in messages, messages
