"""The end-effector frame of a URDF: named, or chosen by a rule; frame names and ids.

The rule: the leaf link below the most movable joints (wheels excluded); when several tie (two
fingers), the one link of their common subtree with a makers' end-effector name
(:data:`EE_NAMES`, tried in order, a prefix such as ``locobot/`` or ``ur5_arm_`` allowed), then
the one whose name holds a fragment of :data:`EE_FRAGMENTS`; otherwise the caller must name it.
"""

from __future__ import annotations

from collections.abc import Sequence

import pinocchio as pin

from wmm_pin.errors import FrameNotFound, InvalidParameter, pass_option
from wmm_pin.urdf_io import URDFInfo

#: Link names the makers give an end effector, most telling first.
EE_NAMES = ("end_effector_link", "ee_gripper_link", "gripper_link", "link_grasp_center")
#: Name fragments of an end-effector frame, tried after :data:`EE_NAMES`.
EE_FRAGMENTS = ("tool", "tcp", "grasp")
#: Frames wmm-pin adds to a model (the planar root joint, the base frame of an offset root).
ADDED_FRAMES = ("universe", "root_joint", "wmm_base", "wmm_base_to_root")


def ranked_leaves(info: URDFInfo, excluded: set[str]) -> list[tuple[int, str]]:
    """(movable joints above, leaf) of every leaf link not in ``excluded``, most first."""
    ranked = [
        (sum(j.movable for j in info.chain(leaf)), leaf)
        for leaf in info.leaves()
        if leaf not in excluded and leaf != info.root
    ]
    return sorted(ranked, key=lambda item: -item[0])


def makers_frame(info: URDFInfo, tied: Sequence[str]) -> str | None:
    """The one link of the tied leaves' common subtree named as an end effector, else None."""
    chains = [[info.root, *(j.child for j in info.chain(leaf))] for leaf in tied]
    common = info.root
    for links in zip(*chains, strict=False):
        if len(set(links)) > 1:
            break
        common = links[0]
    subtree = info.subtree(common)
    for name in EE_NAMES:
        matches = [
            link for link in subtree if link == name or link.endswith(("/" + name, "_" + name))
        ]
        if len(matches) == 1:
            return matches[0]
    for fragment in EE_FRAGMENTS:
        matches = [link for link in subtree if fragment in link.lower()]
        if len(matches) == 1:
            return matches[0]
    return None


def choose_ee_frame(
    info: URDFInfo, model: pin.Model, ee_frame: str | None, excluded: set[str]
) -> tuple[str, str]:
    """``ee_frame`` if the model has it, else the end effector by the rule of the module.

    Returns:
        (the frame, where it came from in words).

    Raises:
        FrameNotFound: ``ee_frame`` is not a frame of the model.
        InvalidParameter: No leaf link, or several tie with no makers' name between them
            (field ``ee_frame``).
    """
    if ee_frame is not None:
        valid = frame_names(model)
        if ee_frame not in valid:
            raise FrameNotFound(ee_frame, valid, what="end-effector frame")
        return ee_frame, "given"
    ranked = ranked_leaves(info, excluded)
    if not ranked:
        raise InvalidParameter("ee_frame", "the URDF has no leaf link but the wheels")
    most = ranked[0][0]
    tied = [leaf for n, leaf in ranked if n == most]
    if len(tied) == 1:
        return tied[0], f"the leaf link below the most movable joints ({most})"
    named = makers_frame(info, tied)
    if named is None:
        raise InvalidParameter(
            "ee_frame",
            f"several leaf links could be the end effector ({', '.join(tied)}) and no link "
            "between them has an end-effector name; " + pass_option("ee_frame"),
        )
    return named, f"the makers' end-effector name between the tied leaves {', '.join(tied)}"


def frame_id(model: pin.Model, name: str) -> int:
    """Id of the frame ``name``: the link's when a link and a joint share the name."""
    if model.existFrame(name, pin.FrameType.BODY):
        return model.getFrameId(name, pin.FrameType.BODY)
    return model.getFrameId(name)


def frame_names(model: pin.Model) -> list[str]:
    """Every frame name but those wmm-pin adds (:data:`ADDED_FRAMES`)."""
    return [f.name for f in model.frames if f.name not in ADDED_FRAMES]
