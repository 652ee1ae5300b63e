"""The format-neutral data model every loader produces and every rule reads.

Conventions (DESIGN §2): column vectors, 4x4 float64 matrices applied as ``M @ p``,
quaternions ``(x, y, z, w)``, times in seconds, lengths in the file's units.
Arrays that come straight from a file may be read-only views of a memory map:
rules never write to them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

ERROR = "error"
WARNING = "warning"
INFO = "info"
SEVERITIES = (ERROR, WARNING, INFO)
SEVERITY_RANK = {INFO: 0, WARNING: 1, ERROR: 2}

T = TypeVar("T")


def cached(obj: Any, key: str, compute: Callable[[], T]) -> T:
    """Memoize ``compute()`` on a model object's ``cache`` dict, so that several rules that
    need the same derived array (used joints, non-zero masks) compute it once per object."""
    cache = obj.cache
    if key not in cache:
        cache[key] = compute()
    return cache[key]


@dataclass(frozen=True)
class Site:
    """Where in the file something came from.

    ``pointer`` is a JSON pointer for glTF (``/skins/0/joints/3``), ``path`` an SdfPath
    for USD, ``line`` a 1-based line for text formats. ``object`` is a human name
    ("skin 'Armature'"), ``joint`` a joint name. ``node`` tells apart the instances of data
    that several nodes use, which ``pointer`` alone does not: for a glTF mesh instanced by
    more than one skinned node, the JSON pointer of this instance's node (``/nodes/3``).
    """

    pointer: str | None = None
    path: str | None = None
    line: int | None = None
    object: str | None = None
    joint: str | None = None
    node: str | None = None

    def child(self, suffix: str | int, obj: str | None = None, joint: str | None = None) -> Site:
        """A site below this one: ``Site('/skins/0').child('joints').child(3)``."""
        pointer = None if self.pointer is None else f"{self.pointer}/{suffix}"
        return Site(pointer, self.path, self.line, obj or self.object, joint or self.joint, self.node)

    def to_dict(self) -> dict[str, Any]:
        return {k: v for k, v in self.__dict__.items() if v is not None}


@dataclass
class LoadIssue:
    """A problem met while loading (only ``IO`` codes; loaders never judge semantics)."""

    code: str
    message: str
    site: Site = field(default_factory=Site)
    data: dict[str, Any] = field(default_factory=dict)


@dataclass
class NodeGraph:
    """The file's node hierarchy as written, before any joint interpretation.

    ``children[i]`` lists the children node indices exactly as the file declares them
    (possibly with cycles, duplicates or out-of-range entries already dropped by the
    loader with an IO007). ``local`` is each node's local matrix ``(N, 4, 4)``.
    ``attached (N,)`` bool, or None when unknown: the node instantiates something of its own
    (glTF: a ``mesh``, a ``camera`` or a ``KHR_lights_punctual`` light).
    ``translation (N,3)``, ``rotation (N,4)``, ``scale (N,3)``: each node's rest TRS (a ``matrix``
    decomposed), the values of the properties an animation does not drive; None when unknown
    (``pose`` then decomposes ``local``).
    """

    names: list[str]
    children: list[list[int]]
    local: np.ndarray
    sites: list[Site]
    attached: np.ndarray | None = None
    translation: np.ndarray | None = None
    rotation: np.ndarray | None = None
    scale: np.ndarray | None = None
    cache: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    @property
    def count(self) -> int:
        return len(self.names)


@dataclass
class Rig:
    """A skeleton: a tree of joints with a rest pose and (optionally) a bind pose.

    - ``joint_names (J,)`` and ``parents (J,)`` int64, -1 for a root. ``parents`` is always
      a forest whose entries are valid indices; what the file declared beyond that
      (cycles, two parents) is kept in ``nodes``/``graph`` for the RIG rules.
    - ``translation (J,3)``, ``rotation (J,4)`` (x, y, z, w), ``scale (J,3)``: local rest TRS.
    - ``rest_world (J,4,4)``: each joint's rest transform in the file's world frame
      (through non-joint ancestors too).
    - ``bind_global (J,4,4)`` or None: the bind pose (inverse of glTF's inverse-bind
      matrices, USD ``bindTransforms``); ``inverse_bind (J,4,4)`` or None as stored.
    - ``nodes (J,)``: for node-graph formats (glTF), the node index of each joint.
    - USD only (None elsewhere): ``joint_paths (J,)`` the Skeleton's ``joints`` tokens exactly as
      written (``joint_names`` are then the ``jointNames`` when authored, else each token's last
      path element); ``parent_paths (J,)`` the parent path each token names (``""`` for a
      top-level joint, None for a token that is not a valid relative prim path: RIG013);
      ``missing_parents (J,)`` bool: the parent path is not a listed joint (RIG011); the loader then
      takes the nearest listed ancestor as the parent, as UsdSkel does, or makes the joint a root
      (``parents`` -1) when no ancestor is listed. Parents come from the paths, not from the joint order
      (a parent listed after its child keeps its index: RIG012 compares ``parents[j] > j``).
    - ``rest_known``: False when the file gives no rest pose at all (a USD Skeleton with neither
      ``restTransforms`` nor ``bindTransforms``): the rest TRS are then identity placeholders, which no
      rule may measure a clip against (CLP004).
    - ``tip_joints (E,)`` int64 and ``tip_offsets (E,3)``, or None: bone tips that are no joints (a BVH
      ``End Site``: the end of its joint's bone, at that offset in the joint's frame). Drawn by the
      pictures; never counted or judged as joints. None for formats without them.
    """

    name: str
    joint_names: list[str]
    parents: np.ndarray
    translation: np.ndarray
    rotation: np.ndarray
    scale: np.ndarray
    rest_world: np.ndarray
    bind_global: np.ndarray | None = None
    inverse_bind: np.ndarray | None = None
    site: Site = field(default_factory=Site)
    joint_sites: list[Site] = field(default_factory=list)
    nodes: np.ndarray | None = None
    skeleton_root: int | None = None
    graph: NodeGraph | None = None
    index: int = 0
    joint_paths: list[str] | None = None
    parent_paths: list[str | None] | None = None
    missing_parents: np.ndarray | None = None
    rest_known: bool = True
    tip_joints: np.ndarray | None = None
    tip_offsets: np.ndarray | None = None
    cache: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    @property
    def joint_count(self) -> int:
        return len(self.joint_names)

    @property
    def present(self) -> np.ndarray:
        """``(J,)`` bool: False for placeholder joints whose reference points at nothing (an IO007)."""
        if self.nodes is None:
            return np.ones(self.joint_count, bool)
        return np.asarray(self.nodes) >= 0

    def joint_site(self, j: int) -> Site:
        if 0 <= j < len(self.joint_sites):
            return self.joint_sites[j]
        return self.site

    def size(self) -> float:
        """A length scale for the rig: the diagonal of its rest joint positions' box."""
        pos = self.rest_world[:, :3, 3] if self.rest_world.size else np.zeros((0, 3))
        pos = pos[np.all(np.isfinite(pos), axis=1)]
        if len(pos) < 2:
            return 0.0
        return float(np.linalg.norm(pos.max(axis=0) - pos.min(axis=0)))


@dataclass
class InfluenceSet:
    """One ``JOINTS_n`` or ``WEIGHTS_n`` attribute as declared, for SKN011."""

    semantic: str
    count: int
    components: int
    component_type: str
    normalized: bool
    site: Site = field(default_factory=Site)


@dataclass
class SkinnedMesh:
    """Geometry with per-vertex influences.

    - ``rig``: the Rig it binds to, or None (a mesh with influences but no skin).
    - ``positions (V,3)``, ``normals (V,3)`` or None, ``triangles (F,3)`` or None.
    - ``joints (V,K)`` integer, ``weights (V,K)`` float32 with normalized integers
      already divided; K may be 0 (a skin binding without influences).
    - ``weight_storage``: ``float``, ``unorm8`` or ``unorm16``; ``weights_raw (V,K)``
      holds the stored integers for the unorm kinds (for exact-sum checks).
    - ``joint_sets``/``weight_sets``: the attribute sets as declared (SKN011).
    - ``bind_shape (4,4)``: geometry bind transform (identity in glTF).
    - ``skinning_method``: ``"lbs"`` or ``"dqs"`` when the file declares one (USD
      ``primvars:skel:skinningMethod``), None when the format has no such setting (glTF: LBS).
    - ``engine_normalizes``: whether the format's reference player divides each vertex's weights by
      the sum of their magnitudes before skinning. True for glTF (three.js's ``GLTFLoader`` calls
      ``SkinnedMesh.normalizeSkinWeights``), False for USD (UsdSkel skins the weights as authored:
      ``UsdSkelBakeSkinning`` moves a vertex whose weights sum to 0.5 half way to the origin). The
      pictures follow it (``rigcheck.skinning.skin_influences``).
    - ``rigid``: the file gives one set of influences for the whole prim (USD ``constant``
      interpolation); ``joints``/``weights`` are then that set broadcast to every vertex
      (read-only, stride 0).
    - ``usdskel_bound``: USD only: whether UsdSkel itself skins the prim (a skinning target of a
      ``SkelRoot`` binding whose influences UsdSkel accepts). False for prims the loader binds from
      authored ``skel:skeleton``/``primvars:skel:*`` that UsdSkel ignores (no ``SkelBindingAPI``, no
      ``SkelRoot``, influences UsdSkel rejects); None for other formats.
    - ``usdskel_unbound``: USD only: why UsdSkel does not skin a prim that has authored joint
      influences (``SkelBindingAPI is not applied``, ``no SkelRoot ancestor``, no skeleton). Such a
      mesh has no rig and no influences (``(V, 0)``, no sets): SKN012 reports it and no other rule
      judges influences that nothing plays. ``usdskel_skeleton``: the ``skel:skeleton`` it names;
      ``usdskel_baked``: ``"points"`` (or ``"transform"``, a rigid prim's) when they are time-sampled, as
      ``UsdSkelBakeSkinning`` writes them: the mesh moves without UsdSkel, the influences are leftovers.
    """

    name: str
    rig: Rig | None
    positions: np.ndarray
    joints: np.ndarray
    weights: np.ndarray
    weight_storage: str = "float"
    weights_raw: np.ndarray | None = None
    normals: np.ndarray | None = None
    triangles: np.ndarray | None = None
    joint_sets: list[InfluenceSet] = field(default_factory=list)
    weight_sets: list[InfluenceSet] = field(default_factory=list)
    bind_shape: np.ndarray = field(default_factory=lambda: np.eye(4))
    site: Site = field(default_factory=Site)
    compressed: bool = False
    skinning_method: str | None = None
    engine_normalizes: bool = True
    rigid: bool = False
    usdskel_bound: bool | None = None
    usdskel_unbound: str | None = None
    usdskel_skeleton: str | None = None
    usdskel_baked: str | None = None
    cache: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    @property
    def vertex_count(self) -> int:
        return int(self.positions.shape[0])

    def influences_per_vertex(self) -> np.ndarray:
        """``(V,)`` uint8: the number of non-zero weights of each vertex (memoized)."""

        def count() -> np.ndarray:
            w = self.weights
            out = np.zeros(w.shape[0] if w.ndim == 2 else 0, np.uint8)
            for k in range(w.shape[1] if w.ndim == 2 else 0):  # per slot column, not per vertex
                out += w[:, k] != 0
            return out

        return cached(self, "influences_per_vertex", count)

    def max_influences(self) -> int:
        n = self.influences_per_vertex()
        return int(n.max()) if n.size else 0

    @property
    def influence_slots(self) -> int:
        return int(self.weights.shape[1]) if self.weights.ndim == 2 else 0


@dataclass
class Channel:
    """One animated property of one joint.

    ``node`` is the target node index in node-graph formats, ``joint`` the index into
    ``rig`` when the target is one of its joints (else -1). ``times (n,)`` float32;
    ``values`` float32 ``(n,3|4)``, or ``(3n,3|4)`` for CUBICSPLINE (in-tangent, value,
    out-tangent per key). Both are read-only, possibly views of the file, and shared by
    channels that share an accessor.

    ``times_shared``: the format stores one list of key times for several channels (a USD SkelAnimation
    attribute: every joint's ``rotations`` share the attribute's time samples; those channels have the
    same ``site.path``). A fix that changes the times of one of them must change all of them alike.
    """

    target: str
    path: str
    times: np.ndarray
    values: np.ndarray
    interpolation: str = "LINEAR"
    node: int = -1
    joint: int = -1
    site: Site = field(default_factory=Site)
    times_shared: bool = False


@dataclass
class Clip:
    """A keyframed animation: channels over joints (or other nodes) of the asset.

    - ``duration``: the last finite key time (seconds); clips start at 0.
    - ``loop``: what the file says (glTF ``extras.loop``, a USD/FBX loop flag), None when silent.
    - ``looping``: whether the rules judge it as a loop, decided by the ``loop`` setting
      (``rigcheck.loops.loops``) when rules run; None before that (rules then use ``auto``).
    - ``rig``: the rig most of its channels animate (the one whose joints its TRS channels target
      most), or None; each channel's ``joint`` indexes that rig (-1 for other targets).
    - ``unread``: the file's channels that are not in ``channels``, counted by why: ``"load"`` (a
      load problem, reported as an IO diagnostic: a bad sampler, unreadable keys, a bad target) or
      ``"extension"`` (glTF: no ``target.node``, a target an extension defines that rigcheck does not
      read). Empty when every channel was read; ``duration`` covers the channels read.
    """

    name: str
    channels: list[Channel]
    duration: float
    loop: bool | None = None
    site: Site = field(default_factory=Site)
    rig: Rig | None = None
    looping: bool | None = None
    unread: dict[str, int] = field(default_factory=dict)
    cache: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)


@dataclass(frozen=True)
class Resource:
    """An external file the asset needs and the loader found: ``path`` (the file as the loader
    resolved it, not followed through symlinks), ``site`` (where the file names it), ``what``
    (``"buffer file"``, ``"image"``, ``"layer"``) and the URI or asset path as written.

    ``found`` False: a file the asset names that the loader looked for and did not use (missing, not a
    file, a link loop or a link out of the folder, over a size limit): its IO003/IO004/IO005 depends on
    the file system, not on the asset's bytes, so the content cache (``rigcheck.cache``) keys it too;
    git (IO008) is asked only about found ones."""

    path: Path
    site: Site
    what: str
    uri: str
    found: bool = True


@dataclass
class Asset:
    """One loaded file: its rigs, skinned meshes, clips and load issues.

    ``up_axis``: the world's up axis, ``"Y"`` (glTF, and USD's default) or ``"Z"`` (USD ``upAxis``
    stage metadata); positions are never rotated by the loader. ``resources``: the external files
    it references (read by nothing after loading; ``rigcheck.resources`` asks git about the ``found``
    ones, ``rigcheck.cache`` keys all of them).
    """

    path: str
    format: str
    rigs: list[Rig] = field(default_factory=list)
    meshes: list[SkinnedMesh] = field(default_factory=list)
    clips: list[Clip] = field(default_factory=list)
    issues: list[LoadIssue] = field(default_factory=list)
    graph: NodeGraph | None = None
    vertices: int = 0
    up_axis: str = "Y"
    resources: list[Resource] = field(default_factory=list)

    def info(self) -> dict[str, int]:
        max_infl = 0
        for m in self.meshes:
            max_infl = max(max_infl, m.max_influences())
        return {
            "joints": sum(r.joint_count for r in self.rigs),
            "skins": len(self.rigs),
            "clips": len(self.clips),
            "max_influences": max_infl,
            "vertices": self.vertices,
        }


@dataclass
class RigPair:
    """A clip of one file beside a skinned rig of another file it is meant to play on: what the
    cross-asset (``XAS``) rules judge. ``rigcheck.xas`` builds it at the end of a lint run from small
    per-file summaries (no Asset is alive by then); its arrays are plain copies, never file views.

    - ``clip``, ``site``, ``path``: the clip's name, Site and file (a report path).
    - ``model``, ``rig``, ``rig_site``: the model's file (a report path), its rig's name and Site;
      ``model_joints`` the rig's joint count, ``rig_size`` its size (the diagonal of its rest joint
      positions' box, in rig space, see below).
    - ``targets (T,)``: the names of the nodes the clip's TRS channels animate (unique, channel order).
    - ``joint (T,)`` int64: each target's index in the model rig's joints, -1 when it is not one of them;
      ``in_model (T,)`` bool: the model's file has a node of that name (a joint of the rig or not).
    - ``clip_parent``, ``model_parent``: per target, the name of its nearest ancestor in the clip's
      file that is a joint of the model rig, and of its parent joint in the model rig; None for a
      root (and for targets that are no joint of the rig).
    - ``clip_length``, ``model_length`` ``(T,)`` float64: the rest length of the bone from each target
      to that parent in the clip's file and in the model, measured in rig space (the frame above the
      rig's root joint factored out, so that a unit scale on an ``Armature`` node above the
      skeleton is not a difference); NaN where there is no bone.
    - ``matched``: ``"names"`` (joint-name matching) or ``"rigs"`` (a ``[tool.rigcheck.rigs]`` group,
      named by ``group``).
    """

    clip: str
    site: Site
    path: str
    model: str
    rig: str
    rig_site: Site
    model_joints: int
    rig_size: float
    targets: list[str]
    joint: np.ndarray
    in_model: np.ndarray
    clip_parent: list[str | None]
    model_parent: list[str | None]
    clip_length: np.ndarray
    model_length: np.ndarray
    matched: str = "names"
    group: str | None = None
    cache: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)
