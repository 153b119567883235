#include "daemon/outputs/vmc/vmc_encoder.hpp"

#include <array>
#include <cmath>

#include "daemon/outputs/vmc/osc_message.hpp"
#include "daemon/outputs/vmc/vmc_coordinates.hpp"
#include "fusion/dem.hpp"
#include "fusion/frame_assembler.hpp"

namespace demtrack::daemon::vmc {
namespace {

constexpr std::string_view kBonePos = "/VMC/Ext/Bone/Pos";
constexpr std::string_view kRootPos = "/VMC/Ext/Root/Pos";
constexpr std::string_view kOk = "/VMC/Ext/OK";
constexpr std::string_view kTime = "/VMC/Ext/T";

// Packs messages into bundles, starting a new one when the next element
// would reach the limit.
class Packer {
 public:
  Packer(std::vector<std::uint8_t>& bytes, std::vector<std::size_t>& ends)
      : bytes_(bytes), ends_(ends), writer_(bytes) {}
  void add(std::string_view address, std::span<const osc::Arg> args) {
    const std::size_t element = 4 + osc::message_size(address, args);
    if (open_ && writer_.size() + element >= kMaxDatagram && writer_.elements() > 0) close();
    if (!open_) {
      writer_.begin(osc::kImmediately);
      open_ = true;
    }
    writer_.add(address, args);
  }
  void close() {
    if (!open_) return;
    ends_.push_back(bytes_.size());
    open_ = false;
  }

 private:
  std::vector<std::uint8_t>& bytes_;
  std::vector<std::size_t>& ends_;
  osc::BundleWriter writer_;
  bool open_ = false;
};

bool usable(const fusion::JointState& j) {
  const Eigen::Quaterniond& q = j.local.real;
  return j.flags.orientation_valid && q.coeffs().allFinite() &&
         std::abs(q.squaredNorm() - 1.0) < 1e-3;
}

}  // namespace

Encoder::Encoder(VmcOptions::Mode mode, const skel::Skeleton& skeleton)
    : bones_(bones_for(mode)), skeleton_(skeleton), neutral_(fusion::neutral_pose(skeleton)) {
  bytes_.reserve(8 * kMaxDatagram);
}

std::span<const std::uint8_t> Encoder::datagram(std::size_t i) const {
  const std::size_t begin = i == 0 ? 0 : ends_[i - 1];
  return std::span<const std::uint8_t>(bytes_).subspan(begin, ends_[i] - begin);
}

void Encoder::encode(const fusion::Frame& frame, double time_s, CalibrationState calibration) {
  bytes_.clear();
  ends_.clear();
  neutral_bones_ = 0;
  Packer packer(bytes_, ends_);

  const std::array<osc::Arg, 8> root = {osc::Str{"root"}, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 1.0f};
  packer.add(kRootPos, root);

  for (const BoneMapping& bone : bones_) {
    // The bone's pose in Unity's parent bone: our local poses from the
    // parent (exclusive) down to the joint, rotations replaced by the
    // neutral pose's where not usable, translations always the rest offsets
    // (the skeleton never changes lengths) — except the hips, whose
    // "offset" is its world position.
    bool neutral = false;
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    Eigen::Vector3d t = Eigen::Vector3d::Zero();
    for (skel::JointIndex k = bone.joint; k != bone.parent && k != skel::kNoParent;
         k = skeleton_.info(k).parent) {
      const fusion::JointState& js = frame.joints[k];
      const bool ok = usable(js);
      neutral = neutral || !ok;
      const Eigen::Quaterniond qk = ok ? js.local.real.normalized() : neutral_[k];
      Eigen::Vector3d tk = skeleton_.info(k).rest_offset;
      if (skeleton_.info(k).parent == skel::kNoParent) {
        const Eigen::Vector3d tw = dem::translation(js.local);
        if (ok && tw.allFinite()) tk = tw;
      }
      // σ_k * σ: rotate then offset.
      t = tk + qk * t;
      q = qk * q;
    }
    if (neutral) ++neutral_bones_;
    const Eigen::Quaterniond qu = to_unity(q);
    const Eigen::Vector3d tu = to_unity(t);
    const std::array<osc::Arg, 8> args = {osc::Str{bone.unity_name},  static_cast<float>(tu.x()),
                                          static_cast<float>(tu.y()), static_cast<float>(tu.z()),
                                          static_cast<float>(qu.x()), static_cast<float>(qu.y()),
                                          static_cast<float>(qu.z()), static_cast<float>(qu.w())};
    packer.add(kBonePos, args);
  }

  const std::array<osc::Arg, 4> ok = {std::int32_t{1}, static_cast<std::int32_t>(calibration),
                                      std::int32_t{0}, std::int32_t{tracking() ? 1 : 0}};
  packer.add(kOk, ok);
  const std::array<osc::Arg, 1> t = {static_cast<float>(time_s)};
  packer.add(kTime, t);
  packer.close();
}

}  // namespace demtrack::daemon::vmc
