# A station announcing itself every second on rt/demtrack/stations
# (demtrack_msgs.idl, Station_; there the name is the DDS key).
std_msgs/Header header  # stamp: CLOCK_REALTIME when sent
string name
string user
string source           # "simulated", "live", "replay"
string pipeline_state   # "running", "stalled"
float64 frame_rate_hz
float64 output_rate_hz
uint64 frames
uint32 lease_ms
DeviceState[] devices
string[] outputs
