# One joint of a DEM frame (demtrack_msgs.idl, DemJoint_).
uint16 index      # skeleton joint index (fusion/skeleton.hpp)
uint16 flags      # bit 0 orientation valid, 1 tracked, 2/3 angular/linear velocity valid, 4 limit active, bits 8-11 source
float64[6] pose   # DEM of the local pose: e1 (rad), e2 (m)
float64[6] twist  # rad/s, m/s in the parent frame
float64[6] rates  # DEM rates
