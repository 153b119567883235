# Every joint of one fused frame (demtrack_msgs.idl, DemFrame_), topic rt/<station>/dem_frames.
std_msgs/Header header  # stamp: CLOCK_REALTIME of the frame time; frame_id "<station>/world"
string station
uint64 seq              # the fuser's frame number
int64 monotonic_ns      # the frame time on the sender's CLOCK_MONOTONIC
DemJoint[] joints
