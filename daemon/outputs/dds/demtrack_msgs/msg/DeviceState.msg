# One device slot of a station (demtrack_msgs.idl, DeviceState_).
string slot
string state   # "streaming", "searching", "simulated", ...
float64 rate_hz
