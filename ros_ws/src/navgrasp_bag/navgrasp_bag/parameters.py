"""The recorder node's parameters, defined once (see navgrasp_common.core.params)."""
from navgrasp_common.core.params import Param, ParamTable

PARAMS = ParamTable("recorder", [
    Param("output", "Bag directory to create; empty: bags/rosbag2_<UTC time> under the current folder.",
          default=""),
    Param("topics", "Topics to record; empty records every topic (also ones that appear later).", default=[]),
    Param("exclude_regex", "Topics matching this regular expression are not recorded.", default=""),
    Param("discovery_period_s", "Wall seconds between looks for new topics.", "s", default=0.1),
    Param("chunk_size", "Bytes of messages per compressed MCAP chunk (also the most lost on SIGKILL).",
          "bytes", default=1048576),
    Param("queue_depth", "Subscription queue depth per topic.", default=1000),
    Param("lockstep", "Take part in the sim bridge's lockstep barrier as node 'recorder'.", default=False),
    Param("lockstep_lead_s", "Sim seconds the simulation may run ahead of the recorder (acks are sent "
          "that far ahead); bounded by the publishers' queue depth at their rates.", "s", default=0.3),
], None)

PARAMETER_TABLES = (PARAMS,)
