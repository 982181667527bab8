"""Text of `ros2 doctor`: its reports ('   TOPIC LIST', then padded 'name: value' items)
and the closing line of the checks. Pure."""
from __future__ import annotations

from typing import List, Sequence, Tuple

Items = Sequence[Tuple[str, object]]
MIN_PADDING = 8
PADDING_EXTRA = 4


def report_text(name: str, items: Items) -> str:
    """One report as ros2doctor prints it: an empty line, the name after three spaces,
    then each item's name padded to the longest name + 4 (at least 8), ': ', its value."""
    lines = ["", f"   {name}"]
    if items:
        longest = max(len(key) for key, _ in items)
        pad = longest + PADDING_EXTRA if longest >= MIN_PADDING else MIN_PADDING
        lines += [f"{key:{pad}}: {value}" for key, value in items]
    return "\n".join(lines) + "\n"


def checks_summary(failed: List[str], total: int) -> str:
    """The closing lines of `ros2 doctor`."""
    if failed:
        return f"\n{len(failed)}/{total} check(s) failed\n\nFailed modules: {' '.join(failed)}\n"
    return f"\nAll {total} checks passed\n\n"
