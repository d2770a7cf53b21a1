# The one folder that includes fastdds/: the DDS bus, QoS, IDL <-> model conversion.
