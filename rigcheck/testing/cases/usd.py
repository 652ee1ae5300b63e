"""Fixture cases for the USD-specific checks: ``.usda`` layers written as text.

Every case starts from ``usd_chain()``: a ``SkelRoot`` holding a ``Skeleton`` of three joints along
+Y (``Hips``, ``Hips/Spine``, ``Hips/Spine/Chest``; rest = bind) and the same skinned tube as the glTF
fixtures (``gltf_builder.skinned_chain``: 104 points, two sorted, normalized influences per point),
optionally with the ``SkelAnimation`` ``bend`` (the CLP fixtures' good clip: Spine swings about Z,
Chest about X, 5 keys over 1 s; translations and scales authored as defaults, since UsdSkel ignores a
SkelAnimation that lacks one of the three). A case changes the joint tokens (and reorders the
per-joint arrays with them) or the animation. ``good`` cases lint clean under every rule; where a
good case can show something a rule deliberately accepts (repeated leaf names, a mesh's own
``skel:joints`` order, names a USD path could not hold in ``jointNames``) it does.

The animation checks are the loader's (an ``IO001``): a ``SkelAnimation`` attribute whose array at
some time sample does not hold one value per joint, or an animation lacking one of translations,
rotations and scales, is not read (no joint transform of it), as UsdSkel poses the rest there (see
``rigcheck/loaders/usd.py``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..fixtures import FixtureCase
from ..gltf_builder import skinned_chain

TOKENS = ("Hips", "Hips/Spine", "Hips/Spine/Chest")
TIME_CODES = (0, 6, 12, 18, 24)  # 24 per second: 0 .. 1 s
X, Z = (1.0, 0.0, 0.0), (0.0, 0.0, 1.0)


def _f(x: float) -> str:
    """A float32 value as text that parses back to the same float32."""
    v = float(np.float32(x))
    return repr(0.0 if v == 0 else v)


def _vecs(a: np.ndarray) -> str:
    return ", ".join("(" + ", ".join(_f(x) for x in row) + ")" for row in np.asarray(a).reshape(len(a), -1))


def _ints(a: np.ndarray) -> str:
    return ", ".join(str(int(x)) for x in np.asarray(a).ravel())


def _floats(a: np.ndarray) -> str:
    return ", ".join(_f(x) for x in np.asarray(a).ravel())


def _translate(t: Sequence[float]) -> str:
    """A USD ``matrix4d`` (row vectors: the translation is the last row) translating by ``t``."""
    return f"((1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), ({_f(t[0])}, {_f(t[1])}, {_f(t[2])}, 1))"


def _matrices(ts: Sequence[Sequence[float]]) -> str:
    return "[\n            " + ",\n            ".join(_translate(t) for t in ts) + "]"


def _quats(axis: tuple[float, float, float], angles: np.ndarray) -> np.ndarray:
    """``(n,4)`` unit quaternions in USD's text order ``(w, x, y, z)`` turning ``angles`` about ``axis``."""
    half = np.asarray(angles, np.float64)[:, None] / 2
    return np.concatenate([np.cos(half), np.sin(half) * np.asarray(axis)], axis=1)


def _swing(peak: float, axis: tuple[float, float, float]) -> np.ndarray:
    t = np.asarray(TIME_CODES, np.float64) / TIME_CODES[-1]
    return _quats(axis, peak * np.sin(np.pi * t))


def _bend_rotations() -> list[np.ndarray]:
    """The good clip's rotations per time code: ``(2, 4)`` (Spine, Chest) in ``(w, x, y, z)``."""
    r1, r2 = _swing(0.6, Z), _swing(0.4, X)
    return [np.stack([r1[k], r2[k]]) for k in range(len(TIME_CODES))]


def bend(
    joints: Sequence[str] = TOKENS[1:],
    rotations: Sequence[np.ndarray] | None = None,
    translations: np.ndarray | None = None,
    name: str = "bend",
) -> str:
    """The ``bend`` SkelAnimation (a child of the Skeleton): ``rotations`` per time code, ``(J,4)`` each
    in ``(w, x, y, z)``, default the two swings; translations (default: the rest ones) and scales (1)
    authored as default values."""
    if rotations is None:
        rotations = _bend_rotations()
    if translations is None:
        translations = np.tile([0.0, 1.0, 0.0], (len(joints), 1))
    samples = ",\n                ".join(f"{tc}: [{_vecs(q)}]" for tc, q in zip(TIME_CODES, rotations, strict=True))
    toks = ", ".join(f'"{j}"' for j in joints)
    return f"""
        def SkelAnimation "{name}"
        {{
            uniform token[] joints = [{toks}]
            float3[] translations = [{_vecs(translations)}]
            quatf[] rotations.timeSamples = {{
                {samples}
            }}
            half3[] scales = [{", ".join("(1, 1, 1)" for _ in joints)}]
        }}"""


def usd_chain(
    tokens: Sequence[str] = TOKENS,
    order: Sequence[int] | None = None,
    rest: Sequence[Sequence[float]] | None = None,
    joint_names: Sequence[str] | None = None,
    mesh_order: Sequence[int] | None = None,
    animation: str | None = None,
) -> str:
    """The text of a ``.usda`` layer: the skinned chain.

    ``order`` lists, for each Skeleton joint in turn, which chain joint (0 = Hips .. 2 = Chest) it is
    (default ``0, 1, 2``; a repeated chain joint is a duplicate entry); every per-joint array follows it.
    ``tokens`` are the Skeleton's ``joints`` in that order, ``rest`` its rest translations (default:
    each joint's translation from its path parent, (0, 1, 0) below the root). ``mesh_order`` gives the
    mesh its own ``skel:joints`` (chain joints in that order) with ``jointIndices`` remapped to it.
    ``animation`` is SkelAnimation text (``bend()``), bound through ``skel:animationSource``.
    """
    _, parts = skinned_chain()
    positions = parts["positions"]
    tris = parts["triangles"].astype(np.int64)
    chain_joints = parts["joints"][:, :2].astype(np.int64)
    weights = parts["weights"][:, :2]
    order = list(range(len(TOKENS))) if order is None else list(order)
    world = [[0.0, float(k), 0.0] for k in order]
    if rest is None:
        rest = [[0.0, 0.0 if k == 0 else 1.0, 0.0] for k in order]
    first = {k: i for i, k in reversed(list(enumerate(order)))}  # chain joint -> its first entry
    skel_index = np.asarray([first[k] for k in range(len(TOKENS))], np.int64)
    indices = skel_index[chain_joints]
    indices[weights == 0] = 0
    mesh_joints = ""
    if mesh_order is not None:
        local = {k: i for i, k in enumerate(mesh_order)}
        indices = np.asarray([local[k] for k in range(len(TOKENS))], np.int64)[chain_joints]
        indices[weights == 0] = 0
        mesh_joints = (
            "\n        uniform token[] skel:joints = [" + ", ".join(f'"{TOKENS[k]}"' for k in mesh_order) + "]"
        )
    names = ""
    if joint_names is not None:
        names = "\n        uniform token[] jointNames = [" + ", ".join(f'"{n}"' for n in joint_names) + "]"
    toks = ", ".join(f'"{t}"' for t in tokens)
    source = "\n        rel skel:animationSource = </Character/Skeleton/bend>" if animation else ""
    return f"""#usda 1.0
(
    defaultPrim = "Character"
    endTimeCode = 24
    startTimeCode = 0
    timeCodesPerSecond = 24
    upAxis = "Y"
)

def SkelRoot "Character" (
    prepend apiSchemas = ["SkelBindingAPI"]
)
{{
    def Skeleton "Skeleton" (
        prepend apiSchemas = ["SkelBindingAPI"]
    )
    {{
        uniform token[] joints = [{toks}]{names}
        uniform matrix4d[] bindTransforms = {_matrices(world)}
        uniform matrix4d[] restTransforms = {_matrices(rest)}{source}{animation or ""}
    }}

    def Mesh "Body" (
        prepend apiSchemas = ["SkelBindingAPI"]
    )
    {{
        rel skel:skeleton = </Character/Skeleton>{mesh_joints}
        point3f[] points = [{_vecs(positions)}]
        int[] faceVertexCounts = [{", ".join("3" for _ in range(len(tris)))}]
        int[] faceVertexIndices = [{_ints(tris)}]
        int[] primvars:skel:jointIndices = [{_ints(indices)}] (
            elementSize = 2
            interpolation = "vertex"
        )
        float[] primvars:skel:jointWeights = [{_floats(weights)}] (
            elementSize = 2
            interpolation = "vertex"
        )
    }}
}}
"""


def good() -> str:
    """Skinned and animated; clean under every rule."""
    return usd_chain(animation=bend())


# -- RIG005 duplicate-joint (USD: by path) --------------------------------------------------


def rig005_good_usd() -> str:
    """Leaf names repeat (``Bone``, ``Bone/Bone``, ``Bone/Bone/Bone``): distinct paths, legal in USD."""
    return usd_chain(tokens=("Bone", "Bone/Bone", "Bone/Bone/Bone"))


def rig005_bad_usd() -> str:
    """``Hips/Spine`` listed twice (entries 1 and 2, the same rest and bind): the mesh uses the first,
    UsdSkel hangs Chest below the second (RIG010: the second drives no vertex of its own)."""
    return usd_chain(tokens=("Hips", "Hips/Spine", "Hips/Spine", "Hips/Spine/Chest"), order=(0, 1, 1, 2))


# -- RIG011 missing-parent ------------------------------------------------------------------


def rig011_good() -> str:
    """Every parent path listed; the mesh names the joints in its own order (``skel:joints``: Hips,
    Chest, Spine; its padding index 0 is Hips in both orders)."""
    return usd_chain(mesh_order=(0, 2, 1))


def rig011_bad() -> str:
    """``Hips/Spine/Neck/Chest``: no ``Hips/Spine/Neck`` joint (UsdSkel parents Chest to Spine; its rest
    transform is written relative to Spine, so nothing else is off)."""
    return usd_chain(tokens=("Hips", "Hips/Spine", "Hips/Spine/Neck/Chest"))


# -- RIG012 misordered-joints ---------------------------------------------------------------


def rig012_good() -> str:
    """Parents first, and the bend animation listing its joints child first (an animation's own order
    is free: it binds by token)."""
    rot = [q[::-1] for q in _bend_rotations()]
    return usd_chain(animation=bend(joints=TOKENS[:0:-1], rotations=rot))


def rig012_bad() -> str:
    """Chest listed before Spine, its parent (every per-joint array reordered with it): UsdSkel rejects
    the skeleton."""
    return usd_chain(tokens=("Hips", "Hips/Spine/Chest", "Hips/Spine"), order=(0, 2, 1))


# -- RIG013 invalid-joint-name (USD paths) ----------------------------------------------------


def rig013_good_usd() -> str:
    """Well-formed paths, with ``jointNames`` (display names) that a path could not hold."""
    return usd_chain(joint_names=("mixamorig:Hips", "mixamorig:Spine", "mixamorig:Spine1"))


ABSOLUTE = tuple(f"/Root/{t}" for t in TOKENS)


def rig013_good_usd_absolute() -> str:
    """Absolute joint paths (``/Root/Hips``, ...), as some exporters write a joint's scene path: schema-valid,
    one tree below ``/Root/Hips`` as UsdSkel's topology builds it (no RIG004, RIG011 or RIG013); the
    animation names its joints the same way."""
    return usd_chain(tokens=ABSOLUTE, animation=bend(joints=ABSOLUTE[1:]))


def rig013_bad_usd() -> str:
    """``Hips/Spine/Chest.001`` (a Blender name): USD reads the ``.`` as a property, so the token is no
    prim path and UsdSkel makes the joint a root (RIG004 too); its rest transform is skeleton-space
    here, so the bind pose still matches."""
    return usd_chain(
        tokens=("Hips", "Hips/Spine", "Hips/Spine/Chest.001"), rest=[[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 2.0, 0.0]]
    )


# -- IO001 for USD: animation arrays of the wrong size ------------------------------------------


def io001_good_usd() -> str:
    """The skinned, animated chain: every SkelAnimation array holds one value per joint."""
    return good()


def io001_bad_usd_animation() -> str:
    """``bend``'s rotations at time code 12 hold 1 value for its 2 joints."""
    rot = _bend_rotations()
    rot[2] = rot[2][:1]
    return usd_chain(animation=bend(rotations=rot))


def io001_bad_usd_no_scales() -> str:
    """``bend`` without ``scales``: UsdSkel composes no joint transform of it (the skeleton stays at rest,
    silently); rigcheck reads none of its translations and rotations either, with one IO001."""
    anim = bend()
    line = next(x for x in anim.splitlines(keepends=True) if "half3[] scales" in x)
    return usd_chain(animation=anim.replace(line, ""))


# -- CLP007 unknown-target (USD: joints UsdSkel drops by design) ------------------------------


def clp007_bad_usd() -> str:
    """``bend`` also keys ``Hips/Spine/Chest/Head``, a joint the Skeleton does not list: UsdSkel's
    AnimMapper drops it (an info)."""
    rot = [np.concatenate([q, q[1:]]) for q in _bend_rotations()]
    return usd_chain(animation=bend(joints=(*TOKENS[1:], "Hips/Spine/Chest/Head"), rotations=rot))


# -- IO009 library-warning: a USD warning that does not stop the read ------------------------------


def io009_bad() -> str:
    """The good chain whose mesh has indexed normals with the index 104 (out of range for its one normal):
    usd-core warns and flattens none; the rig, skin and clip are read (the normals only shade pictures)."""
    text = good()
    at = text.index("        int[] faceVertexCounts")
    idx = ", ".join("104" if i == 1 else "0" for i in range(104))
    normals = (
        '        normal3f[] primvars:normals = [(0, 0, 1)] (\n            interpolation = "vertex"\n        )\n'
        f"        int[] primvars:normals:indices = [{idx}]\n"
    )
    return text[:at] + normals + text[at:]


# -- SKN012 unbound-mesh (USD: influences UsdSkel does not skin) ------------------------------------

_BODY_API = """    def Mesh "Body" (
        prepend apiSchemas = ["SkelBindingAPI"]
    )"""


def skn012_bad_usd_no_api() -> str:
    """The mesh has skel:skeleton and skinning primvars but no ``SkelBindingAPI`` (UsdValidation's
    MissingSkelBindingAPI): UsdSkel does not skin it, and no SKN rule judges its influences."""
    text = good()
    assert _BODY_API in text
    return text.replace(_BODY_API, '    def Mesh "Body"')


def skn012_bad_usd_no_root() -> str:
    """``SkelBindingAPI`` applied, but the character is an ``Xform``, not a ``SkelRoot``: UsdSkel skins
    nothing outside a SkelRoot."""
    return good().replace('def SkelRoot "Character"', 'def Xform "Character"', 1)


# -- CLP004 bone-length-change (USD: against the rest of the skeleton the mesh moves with) ---------------


def clp004_bad_usd_shared() -> str:
    """One SkelAnimation bound on the SkelRoot (``skel:animationSource``, inherited by both skeletons) plays
    on a ``Proxy`` skeleton listed first (no mesh; its Chest rests 1.65 from Spine) and on ``Skeleton``, whose
    mesh moves with it (Chest rests 1.0 away, 64 vertices weighted to it). The clip keys Chest 1.65 from
    Spine: 65% longer than the rest of the skeleton the mesh follows, exactly the proxy's rest."""
    stretched = np.asarray([[0.0, 1.0, 0.0], [0.0, 1.65, 0.0]])
    anim = bend(translations=stretched, name="Anim").replace("\n        ", "\n    ")
    proxy = f"""
    def Skeleton "Proxy" (
        prepend apiSchemas = ["SkelBindingAPI"]
    )
    {{
        uniform token[] joints = [{", ".join(f'"{t}"' for t in TOKENS)}]
        uniform matrix4d[] bindTransforms = {_matrices([[0, 0, 0], [0, 1, 0], [0, 2.65, 0]])}
        uniform matrix4d[] restTransforms = {_matrices([[0, 0, 0], [0, 1, 0], [0, 1.65, 0]])}
    }}
{anim}
"""
    text = usd_chain()
    head = 'def SkelRoot "Character" (\n    prepend apiSchemas = ["SkelBindingAPI"]\n)\n{\n'
    assert head in text
    return text.replace(head, head + "    rel skel:animationSource = </Character/Anim>\n" + proxy, 1)


USDA = ("usda",)

# -- USD cases of the rules that have fixes (issue 13: `rigcheck fix` round trips on USD) ---------------


def _influences(text: str, indices: np.ndarray, weights: np.ndarray) -> str:
    """``text`` (a ``usd_chain`` layer) with the mesh's influences replaced: ``(V, K)`` arrays, elementSize K."""
    k = indices.shape[1]
    head = text[: text.index("        int[] primvars:skel:jointIndices")]
    tail = text[text.index("    }\n}\n", len(head)) :]
    return (
        head
        + f"""        int[] primvars:skel:jointIndices = [{_ints(indices)}] (
            elementSize = {k}
            interpolation = "vertex"
        )
        float[] primvars:skel:jointWeights = [{_floats(weights)}] (
            elementSize = {k}
            interpolation = "vertex"
        )
"""
        + tail
    )


def _chain_influences() -> tuple[np.ndarray, np.ndarray]:
    """The chain's ``(104, 2)`` joint indices and weights as ``usd_chain`` writes them."""
    _, parts = skinned_chain()
    j = parts["joints"][:, :2].astype(np.int64)
    w = parts["weights"][:, :2].astype(np.float32)
    j[w == 0] = 0
    return j, w


def skn001_bad_usd() -> str:
    """Every 4th point's weights scaled by 0.9 (sums of 0.9: UsdSkel skins them as authored)."""
    j, w = _chain_influences()
    w[::4] *= np.float32(0.9)
    return _influences(usd_chain(animation=bend()), j, w)


def skn008_bad_usd() -> str:
    """A third slot (elementSize 3) giving every 3rd point that has two weights a weight of 0.001 on the joint it
    does not use, taken from its first weight."""
    j, w = _chain_influences()
    j3 = np.concatenate([j, np.zeros((len(j), 1), np.int64)], axis=1)
    w3 = np.concatenate([w, np.zeros((len(w), 1), np.float32)], axis=1)
    rows = np.flatnonzero((w[:, 1] > 0) & (np.arange(len(w)) % 3 == 0))
    j3[rows, 2] = 3 - j[rows, 0] - j[rows, 1]
    w3[rows, 2] = np.float32(0.001)
    w3[rows, 0] -= np.float32(0.001)
    j3[w3 == 0] = 0
    return _influences(usd_chain(animation=bend()), j3, w3)


def skn009_bad_usd() -> str:
    """The two influence slots swapped: every point with two unequal weights has the smaller first."""
    j, w = _chain_influences()
    return _influences(usd_chain(animation=bend()), j[:, ::-1].copy(), w[:, ::-1].copy())


def clp002_bad_usd() -> str:
    """``bend``'s Spine key at time code 12 scaled to length 1.02 (a near-unit quaternion)."""
    rot = _bend_rotations()
    rot[2] = rot[2].copy()
    rot[2][0] *= 1.02
    return usd_chain(animation=bend(rotations=rot))


def _ramp(peak: float, axis: tuple[float, float, float]) -> np.ndarray:
    """Keys turning to ``peak`` about ``axis`` at a constant speed."""
    t = np.asarray(TIME_CODES, np.float64) / TIME_CODES[-1]
    return _quats(axis, peak * t)


def clp006_bad_usd() -> str:
    """A SkelAnimation named ``walk`` (a loop by its name) turning Spine 0.6 rad and Chest 0.4 rad at a constant
    speed and never coming back: its last pose is far from its first at the seam (its inner keys are CLP009's)."""
    r1, r2 = _ramp(0.6, Z), _ramp(0.4, X)
    rot = [np.stack([r1[k], r2[k]]) for k in range(len(TIME_CODES))]
    return usd_chain(animation=bend(rotations=rot, name="walk")).replace("Skeleton/bend>", "Skeleton/walk>")


def clp009_bad_usd() -> str:
    """Spine and Chest turn at a constant speed (0.6 and 0.4 rad over 1 s): the three inner keys of both, at the
    same time codes, are reproduced by the slerp of the first and last."""
    r1, r2 = _ramp(0.6, Z), _ramp(0.4, X)
    return usd_chain(animation=bend(rotations=[np.stack([r1[k], r2[k]]) for k in range(len(TIME_CODES))]))


CASES = [
    FixtureCase("IO001", "good-usd", io001_good_usd, "a skinned, animated USD chain", forms=USDA),
    FixtureCase(
        "IO001",
        "bad-usd-animation",
        io001_bad_usd_animation,
        "a SkelAnimation's rotations hold 1 value for 2 joints at one time sample",
        forms=USDA,
    ),
    FixtureCase(
        "IO001",
        "bad-usd-no-scales",
        io001_bad_usd_no_scales,
        "a SkelAnimation with translations and rotations but no scales: UsdSkel plays none of it",
        forms=USDA,
    ),
    FixtureCase("IO009", "good", good, "a skinned, animated USD chain USD reads without a warning", forms=USDA),
    FixtureCase("IO009", "bad", io009_bad, "indexed normals with an index out of range: usd-core warns", forms=USDA),
    FixtureCase(
        "RIG005", "good-usd", rig005_good_usd, "USD joints repeating a leaf name on distinct paths", forms=USDA
    ),
    FixtureCase(
        "RIG005", "bad-usd", rig005_bad_usd, "a USD Skeleton listing the joint path Hips/Spine twice", forms=USDA
    ),
    FixtureCase(
        "CLP007",
        "bad-usd",
        clp007_bad_usd,
        "a SkelAnimation keying Hips/Spine/Chest/Head, which the Skeleton does not list (info)",
        forms=USDA,
    ),
    FixtureCase(
        "SKN012",
        "bad-usd-no-api",
        skn012_bad_usd_no_api,
        "a USD mesh with joint influences but no SkelBindingAPI",
        forms=USDA,
    ),
    FixtureCase(
        "SKN012",
        "bad-usd-no-root",
        skn012_bad_usd_no_root,
        "a USD mesh with SkelBindingAPI and joint influences outside any SkelRoot",
        forms=USDA,
    ),
    FixtureCase(
        "CLP004",
        "bad-usd-shared",
        clp004_bad_usd_shared,
        "a SkelAnimation shared by a proxy skeleton and the skinned one, stretching a weighted bone x1.65",
        forms=USDA,
    ),
    FixtureCase("RIG011", "good", rig011_good, "every USD joint's parent path is listed", forms=USDA),
    FixtureCase(
        "RIG011", "bad", rig011_bad, "the joint Hips/Spine/Neck/Chest without a Hips/Spine/Neck joint", forms=USDA
    ),
    FixtureCase("RIG012", "good", rig012_good, "parents listed before their children", forms=USDA),
    FixtureCase("RIG012", "bad", rig012_bad, "Hips/Spine/Chest listed before Hips/Spine", forms=USDA),
    FixtureCase("RIG013", "good-usd", rig013_good_usd, "well-formed USD joint paths", forms=USDA),
    FixtureCase(
        "RIG013", "good-usd-absolute", rig013_good_usd_absolute, "absolute USD joint paths (/Root/Hips)", forms=USDA
    ),
    FixtureCase("RIG013", "bad-usd", rig013_bad_usd, "the USD joint token Hips/Spine/Chest.001", forms=USDA),
    FixtureCase("SKN001", "bad-usd", skn001_bad_usd, "every 4th point's USD weights sum to 0.9", forms=USDA),
    FixtureCase("SKN008", "bad-usd", skn008_bad_usd, "a third USD slot with a weight of 0.001", forms=USDA),
    FixtureCase("SKN009", "bad-usd", skn009_bad_usd, "USD influence slots with the smaller weight first", forms=USDA),
    FixtureCase("CLP002", "bad-usd", clp002_bad_usd, "a USD rotation key of length 1.02", forms=USDA),
    FixtureCase("CLP006", "bad-usd", clp006_bad_usd, "a USD walk whose last pose is far from its first", forms=USDA),
    FixtureCase("CLP009", "bad-usd", clp009_bad_usd, "USD rotations at a constant speed: 3 inner keys", forms=USDA),
]
