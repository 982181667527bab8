"""Semantic maps of the simulator's worlds for seeds 0-39, as the bridge publishes them.

Stored in data/semantic_maps.json so the filter's unit tests need no simulator; the
top-level test/test_layout.py checks the file still equals what the world generator writes.
"""
import json
import pathlib

from navgrasp_common.core.semantic_map import SemanticMap, semantic_map_from_dict

DATA = pathlib.Path(__file__).resolve().parent / "data" / "semantic_maps.json"
_DOCS = json.loads(DATA.read_text())


def generated_map(seed: int) -> SemanticMap:
    return semantic_map_from_dict(_DOCS[str(seed)])


def seeds():
    return sorted(int(s) for s in _DOCS)
