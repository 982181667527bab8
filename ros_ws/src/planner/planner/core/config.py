"""The planner's configuration: one frozen dataclass per piece, composed (defaults and
units live in the pieces; ``planner/parameters.py`` maps the node's parameters onto
these fields)."""
from __future__ import annotations

from dataclasses import dataclass, field

from .costmap import CostmapConfig
from .follower import FollowerConfig
from .global_planner import SearchConfig
from .progress import ProgressConfig


@dataclass(frozen=True)
class PlannerConfig:
    costmap: CostmapConfig = field(default_factory=CostmapConfig)
    search: SearchConfig = field(default_factory=SearchConfig)
    follower: FollowerConfig = field(default_factory=FollowerConfig)
    progress: ProgressConfig = field(default_factory=ProgressConfig)
