"""A node's resume file: the little state a restarted node resumes from (crash recovery).

A node's topics die with it (transient_local samples live in the writer), so what a
restarted node needs to go on where it stopped is kept where it survives the process:
a small JSON file the node rewrites as it publishes (the particle filter's last pose,
the FSM's memory). Written whole to a temporary file and renamed over the old one, so a
node killed mid-write leaves the previous version, never half a file.
"""
from __future__ import annotations

import json
import os
from typing import Any, Dict, Optional

from .core.text_input import TextInputError, guarded_parse


class ResumeFile:
    """``path``: where the state is kept ('' : nowhere, every call does nothing)."""

    def __init__(self, path: str) -> None:
        self.path = path
        self._tmp = f"{path}.tmp"

    @property
    def enabled(self) -> bool:
        return bool(self.path)

    def write(self, doc: Dict[str, Any]) -> None:
        if not self.path:
            return
        with open(self._tmp, "w", encoding="utf-8") as fh:
            fh.write(json.dumps(doc, separators=(",", ":")))
        os.replace(self._tmp, self.path)

    def read(self) -> Optional[Dict[str, Any]]:
        """The state last written, None when there is none (a first start). Raises
        TextInputError (one line) when the file is unreadable or not a JSON object."""
        if not self.path or not os.path.exists(self.path):
            return None
        try:
            with open(self.path, encoding="utf-8") as fh:
                text = fh.read()
        except OSError as exc:
            raise TextInputError(f"resume file {self.path}: {exc.strerror}") from None
        doc = guarded_parse(text, f"resume file {self.path}", json.loads)
        if not isinstance(doc, dict):
            raise TextInputError(f"resume file {self.path}: not a JSON object")
        return doc
