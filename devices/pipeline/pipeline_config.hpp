// Checks a PipelineConfig and derives the fuser's bindings from its
// device profiles (devices/pipeline/pipeline.hpp): one ImuBinding per profile IMU
// channel, one GloveBinding per glove profile, all keyed by slot name.
#pragma once

#include <optional>
#include <string>

#include "devices/pipeline/pipeline.hpp"
#include "fusion/fuser.hpp"

namespace demtrack {

/// The output period range the pipeline accepts, ns.
inline constexpr std::int64_t kMinOutputPeriodNs = 1'000'000;
inline constexpr std::int64_t kMaxOutputPeriodNs = 1'000'000'000;

/// The fuser configuration for `config`, or nullopt with `error` set to one
/// line naming the slot (or field) and what is wrong. Checks slots, codecs,
/// segments, glove sides, the period and the body measurements; decoders
/// are not built here (see make_decoder).
std::optional<fusion::FuserConfig> build_fuser_config(const PipelineConfig& config,
                                                      std::string& error);

/// Which hand a glove profile is for; nullopt for profiles without a glove.
std::optional<skel::Side> glove_side(const DeviceProfile& profile);

}  // namespace demtrack
