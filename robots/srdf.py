"""What motionkit reads from a MoveIt SRDF: planning groups, end effectors, disabled collision pairs.

pinocchio reads the disabled pairs itself (``removeCollisionPairs``) but has no group parser,
so groups are read here with MoveIt's rules (``srdfdom`` / ``JointModelGroup``):

- ``<joint name>`` adds that joint;
- ``<link name>`` adds the joint whose child is that link;
- ``<chain base_link tip_link>`` adds every joint from the tip up to (not including) the base;
- ``<group name>`` adds that group's joints, recursively.

A group's joints are then the movable ones (fixed joints are dropped) in the model's order,
which is the order MoveIt's goal constraints use for the MotionBenchMaker robots.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path


class SrdfError(ValueError):
    """An SRDF that cannot be read, or a group / link / joint it names that does not exist."""


@dataclass(frozen=True)
class GroupSpec:
    """One ``<group>`` as written: its member elements, unresolved."""

    name: str
    joints: tuple[str, ...] = ()
    links: tuple[str, ...] = ()
    chains: tuple[tuple[str, str], ...] = ()  # (base_link, tip_link)
    subgroups: tuple[str, ...] = ()


@dataclass(frozen=True)
class Srdf:
    """An SRDF file: ``groups`` by name, ``end_effectors`` (name -> (parent_link, parent_group)),
    ``disabled`` link pairs (``<disable_collisions>``), ``group_states`` (group -> state -> joint values).
    """

    path: str
    groups: dict[str, GroupSpec]
    end_effectors: dict[str, tuple[str, str]] = field(default_factory=dict)
    disabled: frozenset[frozenset[str]] = frozenset()
    group_states: dict[str, dict[str, dict[str, float]]] = field(default_factory=dict)

    def group(self, name: str) -> GroupSpec:
        if name not in self.groups:
            raise SrdfError(f"{self.path}: no planning group {name!r}; groups: {', '.join(sorted(self.groups))}")
        return self.groups[name]


def read_srdf(path: str | Path) -> Srdf:
    """Parse ``path``; raises ``SrdfError`` naming the file when it is missing or not XML."""
    path = str(path)
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise SrdfError(f"cannot read SRDF {path}: {exc}") from None
    groups = {}
    for g in root.findall("group"):  # direct children: a nested <group> is a reference
        name = g.get("name")
        if not name:
            raise SrdfError(f"{path}: a <group> without a name")
        groups[name] = GroupSpec(
            name=name,
            joints=tuple(e.get("name") for e in g.findall("joint")),
            links=tuple(e.get("name") for e in g.findall("link")),
            chains=tuple((e.get("base_link"), e.get("tip_link")) for e in g.findall("chain")),
            subgroups=tuple(e.get("name") for e in g.findall("group")),
        )
    end_effectors = {e.get("name"): (e.get("parent_link"), e.get("parent_group") or "")
                     for e in root.iter("end_effector")}
    disabled = frozenset(frozenset((e.get("link1"), e.get("link2"))) for e in root.iter("disable_collisions"))
    states: dict[str, dict[str, dict[str, float]]] = {}
    for s in root.iter("group_state"):
        values = {j.get("name"): float(j.get("value")) for j in s.findall("joint") if j.get("value") is not None}
        states.setdefault(s.get("group"), {})[s.get("name")] = values
    return Srdf(path=path, groups=groups, end_effectors=end_effectors, disabled=disabled, group_states=states)


def group_joint_names(srdf: Srdf, group: str, model) -> tuple[str, ...]:
    """The movable joints of ``group`` in ``model``'s order (a full pinocchio model of the URDF).

    Raises ``SrdfError`` for a group, link or subgroup that does not exist, a chain whose base
    is not an ancestor of its tip, or a group with no movable joint.
    """
    names: set[str] = set()
    _collect(srdf, group, model, names, ())
    movable = [n for n in names if model.existJointName(n)]
    if not movable:
        raise SrdfError(f"{srdf.path}: group {group!r} has no movable joint in the URDF")
    return tuple(sorted(movable, key=model.getJointId))


def _collect(srdf: Srdf, group: str, model, out: set[str], seen: tuple[str, ...]) -> None:
    if group in seen:
        raise SrdfError(f"{srdf.path}: group {group!r} includes itself ({' -> '.join((*seen, group))})")
    spec = srdf.group(group)
    out.update(spec.joints)
    for link in spec.links:
        j = _link_joint(srdf, model, link, group)
        if j > 0:
            out.add(model.names[j])
    for base, tip in spec.chains:
        out.update(_chain_joints(srdf, model, base, tip, group))
    for sub in spec.subgroups:
        _collect(srdf, sub, model, out, (*seen, group))


def _link_joint(srdf: Srdf, model, link: str, group: str) -> int:
    """The movable joint that moves ``link`` (0: the link is on the fixed base)."""
    import pinocchio as pin

    if not model.existFrame(link, pin.FrameType.BODY):
        raise SrdfError(f"{srdf.path}: group {group!r} names link {link!r}, which the URDF does not have")
    return int(model.frames[model.getFrameId(link, pin.FrameType.BODY)].parentJoint)


def _chain_joints(srdf: Srdf, model, base: str, tip: str, group: str) -> list[str]:
    """Movable joints from ``tip`` up to ``base`` (MoveIt: the joints between the two links)."""
    j_tip = _link_joint(srdf, model, tip, group)
    j_base = _link_joint(srdf, model, base, group)
    out = []
    j = j_tip
    while j != j_base:
        if j == 0:
            raise SrdfError(f"{srdf.path}: group {group!r}: chain base {base!r} is not an ancestor of tip {tip!r}")
        out.append(model.names[j])
        j = int(model.parents[j])
    return out


def group_tip_link(srdf: Srdf, group: str) -> str | None:
    """The link a group ends at, when the SRDF says: its (first) chain's tip, else the parent link of an
    end effector attached to this group; None otherwise."""
    spec = srdf.group(group)
    if spec.chains:
        return spec.chains[0][1]
    for parent_link, parent_group in srdf.end_effectors.values():
        if parent_group == group:
            return parent_link
    for sub in spec.subgroups:
        tip = group_tip_link(srdf, sub)
        if tip is not None:
            return tip
    return None
