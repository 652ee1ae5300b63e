"""The rule catalogue as agreed in DESIGN §4: code -> (name, default severity, what it checks).

Codes are permanent: never renumbered or reused. Every registered rule must match its row
here (a meta-test checks it); rows of rules not yet written document what is planned.
"""

from __future__ import annotations

from .model import ERROR, INFO, WARNING

CATALOGUE: dict[str, tuple[str, str, str]] = {
    "IO001": ("unreadable-asset", ERROR, "file cannot be parsed (truncated GLB, bad JSON, bad USD layer)"),
    "IO002": ("unsupported-format", ERROR, "extension or content not a supported format"),
    "IO003": ("missing-resource", ERROR, "external buffer/image not found"),
    "IO004": ("resource-outside-root", ERROR, "URI is absolute, remote, or escapes the asset's folder: not read"),
    "IO005": ("resource-limit", ERROR, "counts or sizes beyond the configured limits, before allocating"),
    "IO006": ("compressed-data-unchecked", WARNING, "compressed geometry not decoded: skin rules skipped"),
    "IO007": ("invalid-reference", ERROR, "an index or path in the document points at nothing"),
    "IO008": ("untracked-resource", WARNING, "a referenced file git does not track: a clone will not have it"),
    "IO009": (
        "library-warning",
        INFO,
        "a warning of the format library (usd-core) that does not stop rigs, skins or clips being read",
    ),
    "IO010": ("internal-error", ERROR, "a rule stopped on this file with an internal error: its findings are missing"),
    "RIG001": ("joint-cycle", ERROR, "the joint hierarchy contains a cycle"),
    "RIG002": ("multiple-parents", ERROR, "a node is the child of two parents"),
    "RIG003": ("no-common-root", ERROR, "a skin's joints share no common root / `skeleton` is not an ancestor"),
    "RIG004": ("multiple-roots", WARNING, "a rig has more than one root joint"),
    "RIG005": ("duplicate-joint", ERROR, "a joint listed twice in one rig; duplicate joint names"),
    "RIG006": ("invalid-bind-matrix", ERROR, "inverse bind matrix non-finite, non-affine or singular"),
    "RIG007": (
        "bind-pose-mismatch",
        WARNING,
        "bind pose differs from the rest pose beyond tolerance (relative to rig size)",
    ),
    "RIG008": ("joint-scale", WARNING, "rest/bind transforms with non-unit, non-uniform or negative scale"),
    "RIG009": ("joint-budget", WARNING, "more joints than the profile allows (`max-joints`, 256)"),
    "RIG010": ("unused-joint", INFO, "joint drives no vertex and no descendant does"),
    "RIG011": ("missing-parent", ERROR, "a USD joint path whose parent is not listed"),
    "RIG012": ("misordered-joints", ERROR, "a parent listed after its child (USD)"),
    "RIG013": ("invalid-joint-name", ERROR, "empty or ill-formed joint name/path"),
    "SKN001": (
        "non-normalized-weights",
        ERROR,
        "per-vertex weight sum ≠ 1 (float: 2e-7 per non-zero weight; unorm: exact integer sum)",
    ),
    "SKN002": ("too-many-influences", ERROR, "more non-zero influences than `max-influences` (profile, 4)"),
    "SKN003": ("negative-weight", ERROR, "a weight below 0"),
    "SKN004": ("joint-index-out-of-range", ERROR, "a joint index ≥ the rig's joint count"),
    "SKN005": ("duplicate-joint-influence", ERROR, "a joint used twice in one vertex's influences"),
    "SKN006": ("unweighted-vertex", ERROR, "all weights of a vertex are zero"),
    "SKN007": ("non-finite-weight", ERROR, "NaN or infinite weight"),
    "SKN008": ("negligible-weight", INFO, "non-zero weight below `threshold` (1/255) that costs a slot"),
    "SKN009": ("unsorted-influences", INFO, "influences not in descending weight order"),
    "SKN010": ("zero-weight-joint", WARNING, "a slot with weight 0 but a non-zero joint index"),
    "SKN011": ("joints-weights-mismatch", ERROR, "JOINTS/WEIGHTS set counts, element counts or element sizes disagree"),
    "SKN012": ("unbound-mesh", ERROR, "skinned mesh without a rig, or a rig binding without influences"),
    "SKN013": ("stray-weight", WARNING, "weight on a joint far from the vertex (relative to rig size)"),
    "CLP001": ("non-increasing-key-times", ERROR, "key times not strictly increasing, or negative"),
    "CLP002": ("non-unit-quaternion", ERROR, "rotation key not unit length (±0.00769)"),
    "CLP003": ("quaternion-sign-flip", WARNING, "consecutive rotation keys in opposite hemispheres"),
    "CLP004": ("bone-length-change", WARNING, "animated translation of a non-root joint changes its bone length"),
    "CLP005": ("animated-scale", WARNING, "a joint's animated scale differs from 1"),
    "CLP006": ("loop-discontinuity", WARNING, "a looping clip's last pose (or velocity) does not meet its first"),
    "CLP007": ("unknown-target", WARNING, "a channel targets a joint that is not in the rig"),
    "CLP008": ("constant-channel", INFO, "a channel whose values never change (bytes wasted)"),
    "CLP009": ("redundant-keys", INFO, "keys removable within tolerance (share and bytes saveable)"),
    "CLP010": ("non-finite-key", ERROR, "NaN or infinite time or value"),
    "CLP011": ("key-count-mismatch", ERROR, "values count does not match times count (×3 for CUBICSPLINE)"),
    "CLP012": ("pose-pop", WARNING, "a joint's angular speed spikes between two keys (glitch/pop)"),
    "CLP013": ("partial-clip-range", INFO, "channels of one clip cover different time ranges"),
    "CLP014": ("zero-duration-clip", WARNING, "a clip with no duration"),
    "XAS001": ("rig-mismatch", ERROR, "a clip and a skinned model meant to share a rig do not (names, hierarchy)"),
    "XAS002": ("rest-pose-mismatch", WARNING, "same rig by names, different rest-pose bone lengths"),
    "VIS001": (
        "lbs-collapse",
        WARNING,
        "LBS loses volume against DQS beyond tolerance at a sampled pose (candy-wrapper)",
    ),
}
