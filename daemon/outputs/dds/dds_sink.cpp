#include "daemon/outputs/dds/dds_sink.hpp"

#ifdef DEMTRACK_HAVE_CYCLONEDDS
#include <dds/dds.h>
#include <time.h>

#include <mutex>
#include <vector>

#include "daemon/outputs/dds/dds_domain.hpp"
#include "daemon/outputs/dds/dds_qos.hpp"
#include "daemon/outputs/dds/ros2_frame_messages.hpp"
#include "daemon/outputs/dds/station_announcement_message.hpp"
#include "daemon/outputs/output_rate.hpp"
#endif

namespace demtrack::daemon {

std::string ros2_tf_topic() { return "rt/tf"; }
std::string ros2_joint_states_topic(const std::string& station) {
  return "rt/" + station + "/joint_states";
}
std::string dem_frames_topic(const std::string& station) { return "rt/" + station + "/dem_frames"; }
std::string stations_topic() { return "rt/demtrack/stations"; }

#ifndef DEMTRACK_HAVE_CYCLONEDDS

bool dds_available() { return false; }

std::unique_ptr<FrameSink> make_dds_sink(const DdsOptions&, const skel::Skeleton&,
                                         std::string& error, StationAnnouncementSource) {
  error = "built without Cyclone DDS";
  return nullptr;
}

#else

bool dds_available() { return true; }

namespace {

constexpr std::int64_t kAnnouncePeriodNs = 1'000'000'000;

std::int64_t clock_ns(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// The participant and its writers; deleting the participant deletes them.
struct DdsWriters {
  std::shared_ptr<DdsDomain> domain;
  dds_entity_t participant = 0;
  dds_entity_t tf = 0;
  dds_entity_t joint_states = 0;
  dds_entity_t dem_frames = 0;
  dds_entity_t stations = 0;
};

class DdsSink final : public FrameSink {
 public:
  DdsSink(const DdsOptions& o, const skel::Skeleton& skeleton, DdsWriters w,
          StationAnnouncementSource announcement)
      : name_("dds domain " + std::to_string(o.domain) + " " + ros2_joint_states_topic(o.station)),
        options_(o),
        w_(std::move(w)),
        rate_(o.rate_hz),
        messages_(o.station, skeleton),
        announcement_(std::move(announcement)) {}
  ~DdsSink() override { dds_delete(w_.participant); }

  std::string name() const override { return name_; }

  void write(const fusion::Frame& frame) override {
    if (!rate_.due(frame.t_ns)) return;
    // The frame time on CLOCK_REALTIME: its age on CLOCK_MONOTONIC, now.
    const std::int64_t realtime_ns =
        clock_ns(CLOCK_REALTIME) - (clock_ns(CLOCK_MONOTONIC) - frame.t_ns);
    messages_.fill(frame, realtime_ns);
    const dds_return_t rc[3] = {dds_write(w_.tf, &messages_.tf()),
                                dds_write(w_.joint_states, &messages_.joint_states()),
                                dds_write(w_.dem_frames, &messages_.dem_frame())};
    const bool announce = !announced_ || frame.t_ns - last_announce_ns_ >= kAnnouncePeriodNs;
    std::lock_guard lock(mutex_);
    ++stats_.frames;
    for (const dds_return_t r : rc) count(r, "dds_write");
    stats_.bytes += kBytesPerFrame;
    if (announce) {
      announced_ = true;
      last_announce_ns_ = frame.t_ns;
      StationAnnouncement a = announcement_ ? announcement_() : StationAnnouncement{};
      StationAnnouncementMessage m(options_, a, clock_ns(CLOCK_REALTIME));  // when sent
      count(dds_write(w_.stations, &m.sample()), "dds_write station");
    }
  }

  SinkStats stats() const override {
    std::lock_guard lock(mutex_);
    return stats_;
  }

 private:
  // CDR payload of one frame's three samples, roughly (tf ≈ 61 × 110 B,
  // joint_states ≈ 183 × 40 B, DEM ≈ 61 × 148 B): for the status only.
  static constexpr std::uint64_t kBytesPerFrame = 6700 + 7300 + 9000;

  void count(dds_return_t rc, const char* what) {
    if (rc == DDS_RETCODE_OK) {
      ++stats_.messages;
    } else {
      ++stats_.errors;
      stats_.last_error = std::string(what) + ": " + dds_strretcode(rc);
    }
  }

  std::string name_;
  DdsOptions options_;
  DdsWriters w_;
  OutputRate rate_;
  Ros2FrameMessages messages_;
  StationAnnouncementSource announcement_;
  bool announced_ = false;
  std::int64_t last_announce_ns_ = 0;
  mutable std::mutex mutex_;
  SinkStats stats_;
};

dds_entity_t make_writer(dds_entity_t participant, const dds_topic_descriptor_t* type,
                         const std::string& topic_name, dds_qos_t* qos, std::string& error) {
  const dds_entity_t topic =
      dds_create_topic(participant, type, topic_name.c_str(), nullptr, nullptr);
  if (topic < 0) {
    error = "dds_create_topic " + topic_name + ": " + dds_strretcode(topic);
    dds_delete_qos(qos);
    return topic;
  }
  const dds_entity_t writer = dds_create_writer(participant, topic, qos, nullptr);
  dds_delete_qos(qos);
  if (writer < 0) error = "dds_create_writer " + topic_name + ": " + dds_strretcode(writer);
  return writer;
}

}  // namespace

std::unique_ptr<FrameSink> make_dds_sink(const DdsOptions& options, const skel::Skeleton& skeleton,
                                         std::string& error,
                                         StationAnnouncementSource announcement) {
  if (options.domain > 232) {  // DDSI-RTPS port mapping limits domain ids to 0 … 232
    error = "DDS domain " + std::to_string(options.domain) + " out of range 0 … 232";
    return nullptr;
  }
  DdsWriters w;
  w.domain = DdsDomain::acquire(options.domain,
                                cyclone_config_xml(options.interfaces, options.lease_s), error);
  if (!w.domain) return nullptr;
  w.participant = dds_create_participant(options.domain, nullptr, nullptr);
  if (w.participant < 0) {
    error = std::string("dds_create_participant: ") + dds_strretcode(w.participant);
    return nullptr;
  }
  const std::string& st = options.station;
  if ((w.tf = make_writer(w.participant, &tf2_msgs_msg_dds__TFMessage__desc, ros2_tf_topic(),
                          ros2_default_qos(), error)) < 0 ||
      (w.joint_states = make_writer(w.participant, &sensor_msgs_msg_dds__JointState__desc,
                                    ros2_joint_states_topic(st), ros2_default_qos(), error)) < 0 ||
      (w.dem_frames = make_writer(w.participant, &demtrack_msgs_msg_dds__DemFrame__desc,
                                  dem_frames_topic(st), ros2_default_qos(), error)) < 0 ||
      (w.stations = make_writer(w.participant, &demtrack_msgs_msg_dds__Station__desc,
                                stations_topic(), station_announcement_qos(), error)) < 0) {
    dds_delete(w.participant);
    return nullptr;
  }
  return std::make_unique<DdsSink>(options, skeleton, std::move(w), std::move(announcement));
}

#endif

}  // namespace demtrack::daemon
