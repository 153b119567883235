#include "daemon/outputs/dds/dds_sink.hpp"

#include <cctype>

#ifdef DEMTRACK_HAVE_CYCLONEDDS
#include <dds/dds.h>

#include <mutex>
#include <vector>

#include "daemon/outputs/dem_stream/dem_stream_sink.hpp"
#include "daemon/outputs/output_rate.hpp"
#include "dds_joints.h"
#endif

namespace demtrack::daemon {

std::string dds_topic_name(const std::string& station) {
  std::string s = station;
  for (char& c : s) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') c = '_';
  }
  return "demtrack/" + s + "/joints";
}

#ifndef DEMTRACK_HAVE_CYCLONEDDS

bool dds_available() { return false; }

std::unique_ptr<FrameSink> make_dds_sink(const DdsOptions&, const skel::Skeleton&,
                                         std::string& error) {
  error = "built without Cyclone DDS";
  return nullptr;
}

#else

bool dds_available() { return true; }

namespace {

class DdsSink final : public FrameSink {
 public:
  DdsSink(const DdsOptions& o, dds_entity_t participant, dds_entity_t writer)
      : name_("dds domain " + std::to_string(o.domain) + " " + dds_topic_name(o.station)),
        station_(o.station),
        participant_(participant),
        writer_(writer),
        rate_(o.rate_hz),
        joints_(skel::kJointCount) {}
  ~DdsSink() override { dds_delete(participant_); }

  std::string name() const override { return name_; }

  void write(const fusion::Frame& frame) override {
    if (!rate_.due(frame.t_ns)) return;
    for (std::size_t j = 0; j < skel::kJointCount; ++j) {
      const fusion::JointState& s = frame.joints[j];
      demtrack_dds_JointState& d = joints_[j];
      d.index = static_cast<std::uint16_t>(j);
      d.flags = stream_flags(s.flags);
      const Eigen::Vector3d* parts[6] = {&s.pose.rot,  &s.pose.lin,  &s.twist.ang,
                                         &s.twist.lin, &s.rates.rot, &s.rates.lin};
      double* out[3] = {d.pose, d.twist, d.rates};
      bool finite = true;
      for (int k = 0; k < 6; ++k) {
        for (int i = 0; i < 3; ++i) {
          const double v = (*parts[k])[i];
          finite = finite && std::isfinite(v);
          out[k / 2][(k % 2) * 3 + i] = v;
        }
      }
      if (!finite) {  // never a NaN on the wire: neutral, flagged invalid
        d = demtrack_dds_JointState{};
        d.index = static_cast<std::uint16_t>(j);
        d.flags =
            static_cast<std::uint16_t>(static_cast<unsigned>(fusion::PoseSource::invalid) << 8);
      }
    }
    demtrack_dds_JointFrame sample{};
    sample.station = station_.data();
    sample.seq = frame.seq;
    sample.t_ns = frame.t_ns;
    sample.joints._buffer = joints_.data();
    sample.joints._length = static_cast<std::uint32_t>(joints_.size());
    sample.joints._maximum = static_cast<std::uint32_t>(joints_.size());
    sample.joints._release = false;
    const dds_return_t rc = dds_write(writer_, &sample);
    std::lock_guard lock(mutex_);
    ++stats_.frames;
    if (rc == DDS_RETCODE_OK) {
      ++stats_.messages;
      stats_.bytes += sizeof(demtrack_dds_JointState) * joints_.size();
    } else {
      ++stats_.errors;
      stats_.last_error = std::string("dds_write: ") + dds_strretcode(rc);
    }
  }

  SinkStats stats() const override {
    std::lock_guard lock(mutex_);
    return stats_;
  }

 private:
  std::string name_;
  std::string station_;
  dds_entity_t participant_;
  dds_entity_t writer_;
  OutputRate rate_;
  std::vector<demtrack_dds_JointState> joints_;
  mutable std::mutex mutex_;
  SinkStats stats_;
};

}  // namespace

std::unique_ptr<FrameSink> make_dds_sink(const DdsOptions& options, const skel::Skeleton&,
                                         std::string& error) {
  if (options.domain > 232) {  // DDSI-RTPS port mapping limits domain ids to 0 … 232
    error = "DDS domain " + std::to_string(options.domain) + " out of range 0 … 232";
    return nullptr;
  }
  const dds_entity_t participant = dds_create_participant(options.domain, nullptr, nullptr);
  if (participant < 0) {
    error = std::string("dds_create_participant: ") + dds_strretcode(participant);
    return nullptr;
  }
  const std::string topic_name = dds_topic_name(options.station);
  const dds_entity_t topic = dds_create_topic(participant, &demtrack_dds_JointFrame_desc,
                                              topic_name.c_str(), nullptr, nullptr);
  if (topic < 0) {
    error = "dds_create_topic " + topic_name + ": " + dds_strretcode(topic);
    dds_delete(participant);
    return nullptr;
  }
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
  const dds_entity_t writer = dds_create_writer(participant, topic, qos, nullptr);
  dds_delete_qos(qos);
  if (writer < 0) {
    error = std::string("dds_create_writer: ") + dds_strretcode(writer);
    dds_delete(participant);
    return nullptr;
  }
  return std::make_unique<DdsSink>(options, participant, writer);
}

#endif

}  // namespace demtrack::daemon
