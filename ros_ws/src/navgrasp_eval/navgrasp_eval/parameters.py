"""The referee's parameters, defined once (core ones are RefereeConfig fields)."""
from navgrasp_common.core.params import Param, ParamTable

from .referee_core import RefereeConfig

REFEREE = ParamTable("referee", [
    Param("lift_min_m", "The cylinder must be at least this above its spawn height.", "m", field="lift_min_m"),
    Param("hold_s", "... for this long (sim s) ...", "s", field="hold_s"),
    Param("slip_max_m", "... moving less than this relative to the TCP.", "m", field="slip_max_m"),
    Param("target_radius_m", "Between the pads: the TCP inside the cylinder, of this radius ...", "m",
          field="target_radius_m"),
    Param("target_half_height_m", "... and this half height.", "m", field="target_half_height_m"),
    Param("effort_limit", "A peak |effort| / limit at or above this is a joint at its limit.",
          field="effort_limit"),
    Param("ignore_effort_joints", "Joints whose effort is not judged (the wheels hit their limits braking).",
          default=["FL", "FR", "BL", "BR"]),
    Param("place_height_tolerance_m", "Placed: back at its spawn height within this.", "m",
          field="place_height_tolerance_m"),
    Param("upright_max_rad", "Placed: its axis within this of vertical.", "rad", field="upright_max_rad"),
    Param("released_m", "Placed: its centre at least this far from the TCP.", "m", field="released_m"),
    Param("duration_s", "Sim seconds to watch at most (0: until the FSM ends).", "s", default=0.0),
    Param("end_after_s", "After the FSM's final state: sim seconds still watched (the hold, the place).",
          "s", default=1.0),
    Param("summary_path", "Where the verdict is written as JSON at the end ('' : nowhere).", default=""),
    Param("lockstep", "Take part in the lockstep as node 'referee' (acking ahead: nobody reads it).",
          default=True),
    Param("lockstep_lead_s", "How far (sim s) the bridge may run ahead of the referee.", "s", default=0.3),
], RefereeConfig)

PARAMETER_TABLES = (REFEREE,)
