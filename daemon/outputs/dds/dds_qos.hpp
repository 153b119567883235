// The QoS of our DDS topics, shared by the output and the readers
// (`demtrack stations`, tests). Caller deletes with dds_delete_qos.
#pragma once

#ifdef DEMTRACK_HAVE_CYCLONEDDS

#include <dds/dds.h>

namespace demtrack::daemon {

/// rclcpp's default (rmw_qos_profile_default): reliable, volatile, keep
/// last 10; XCDR1, the representation rmw_cyclonedds_cpp reads and writes.
inline dds_qos_t* ros2_default_qos() {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 10);
  const dds_data_representation_id_t xcdr1 = DDS_DATA_REPRESENTATION_XCDR1;
  dds_qset_data_representation(q, 1, &xcdr1);
  return q;
}

/// The station announcement: reliable, transient local, keep last 1 per
/// station, so a reader that joins later gets every live station's newest.
inline dds_qos_t* station_announcement_qos() {
  dds_qos_t* q = ros2_default_qos();
  dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
  return q;
}

}  // namespace demtrack::daemon

#endif
