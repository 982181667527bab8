"""Everything the node needs for one robot, built once from /robot_description.

Pure Python + numpy. :func:`make_arm` parses the URDF, builds the IK solver (with its
collision model), the grasp planner, the base placer and the phase machine's context, and
keeps the settings consistent: the collision checks assume the pads at the grasp's open
opening, and the phase machine's open / close / hold openings are the grasp's, clipped to
what the finger limits allow.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

from .config import ArmConfig
from .grasp import GraspPlanner
from .ik import IkSolver
from .kinematics import KinematicChain
from .phases import PhaseContext
from .placement import BasePlacer


@dataclass(frozen=True)
class Arm:
    chain: KinematicChain
    solver: IkSolver
    planner: GraspPlanner
    placer: BasePlacer
    context: PhaseContext
    config: ArmConfig


def make_arm(urdf_text: str | bytes, config: ArmConfig = ArmConfig()) -> Arm:
    """The kinematics, planners and phase context for the robot in ``urdf_text``.
    Raises :class:`~arm_control.core.kinematics.UrdfError` for an unusable description."""
    chain = KinematicChain.from_urdf(urdf_text)
    lo, hi = chain.opening_range()
    grasp = replace(config.grasp, open_opening=min(config.grasp.open_opening, hi),
                    close_opening=max(config.grasp.close_opening, lo))
    ik = replace(config.ik, finger_opening=grasp.open_opening)
    config = replace(config, ik=ik, grasp=grasp)
    if len(config.phases.joint_tolerance) != len(chain.joint_names):
        raise ValueError(f"joint_tolerance has {len(config.phases.joint_tolerance)} values for "
                         f"{len(chain.joint_names)} joints {list(chain.joint_names)}")
    solver = IkSolver(chain, ik)
    planner = GraspPlanner(solver, grasp)
    placer = BasePlacer(planner, config.placement)
    context = PhaseContext(chain.joint_names, chain.limits.velocity, chain.finger_open_gap(),
                           chain.limits.lower, chain.limits.upper, open_opening=grasp.open_opening,
                           close_opening=grasp.close_opening, hold_opening=grasp.hold_opening,
                           config=config.phases, trajectory=config.trajectory)
    return Arm(chain, solver, planner, placer, context, config)
