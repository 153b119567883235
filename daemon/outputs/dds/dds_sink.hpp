// The Cyclone DDS output: one topic per station carrying every joint's
// DEM pose, twist and rates (daemon/outputs/dds/dds_joints.idl), for many stations
// feeding one shared simulation. QoS: best effort, keep last 1 — a late
// frame is worth nothing to a real-time consumer, so nothing is resent
// and a slow reader sees the newest frame. Built only when CMake finds
// CycloneDDS (DEMTRACK_WITH_DDS); otherwise the factory says so.
#pragma once

#include <memory>
#include <string>

#include "daemon/outputs/frame_sink.hpp"
#include "daemon/outputs/output_options.hpp"
#include "fusion/skeleton.hpp"

namespace demtrack::daemon {

/// The topic name for `station`: "demtrack/<station>/joints", with every
/// character of the station outside [A-Za-z0-9_] replaced by '_' (Cyclone
/// accepts only those and '/' in topic names).
std::string dds_topic_name(const std::string& station);

/// True when this build has the Cyclone DDS output.
bool dds_available();

/// Null and `error` on failure ("built without Cyclone DDS" when not
/// available; Cyclone's message when a participant, topic or writer
/// cannot be created).
std::unique_ptr<FrameSink> make_dds_sink(const DdsOptions& options, const skel::Skeleton& skeleton,
                                         std::string& error);

}  // namespace demtrack::daemon
