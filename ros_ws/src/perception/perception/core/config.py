"""Everything the perception node configures in its core, as one dataclass."""
from __future__ import annotations

from dataclasses import dataclass, field

from .pipeline import PipelineParams
from .sync import SyncParams
from .tracking import SceneMapParams


@dataclass(frozen=True)
class PerceptionConfig:
    pipeline: PipelineParams = field(default_factory=PipelineParams)  # one frame's processing
    scene: SceneMapParams = field(default_factory=SceneMapParams)  # fusing frames into the scene map
    sync: SyncParams = field(default_factory=SyncParams)  # pairing colour, depth, info and pose
