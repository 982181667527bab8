"""The one exception type the perception core raises for malformed input.

Structural problems (wrong array shape or dtype, image sizes that disagree with each
other or with the intrinsics, a non-finite or non-rigid camera transform, impossible
intrinsics) raise :class:`InvalidInputError`. Well-formed input that simply holds
nothing measurable (for example a depth image that is all NaN or +inf) is *not* an
error: :func:`perception.core.pipeline.process_frame` returns an empty result whose
``reason`` string says why.
"""
from __future__ import annotations


class InvalidInputError(ValueError):
    """Input that violates the core's contract; the message names the offending input."""
