"""The arm_control core's whole configuration: one frozen dataclass of the module configs.

Pure Python. Every default here is the parameter's default (``arm_control/parameters.py``
maps parameter names onto these fields; the YAML in ``config/`` is generated from it).
"""
from __future__ import annotations

from dataclasses import dataclass, field

from .grasp import GraspConfig
from .ik import IkConfig
from .phases import PhaseConfig
from .placement import PlacementConfig
from .trajectory import TrajectoryConfig


@dataclass(frozen=True)
class ArmConfig:
    ik: IkConfig = field(default_factory=IkConfig)
    grasp: GraspConfig = field(default_factory=GraspConfig)
    placement: PlacementConfig = field(default_factory=PlacementConfig)
    trajectory: TrajectoryConfig = field(default_factory=TrajectoryConfig)
    phases: PhaseConfig = field(default_factory=PhaseConfig)
