// The frame of the transports' shared behaviour suites (hid_testbed.hpp,
// usb_testbed.hpp): one value-parameterised suite per transport whose
// parameter makes a testbed, so the same cases run in every tier that
// instantiates them:
//
//   INSTANTIATE_TEST_SUITE_P(
//       Kernel, HidTransport,
//       ::testing::Values(HidTier{"uhid", make_testbed<HidTestbed, UhidTestbed>}),
//       tier_name<HidTier>);
//
// The cases are linked in as object files (tests/drivers/CMakeLists.txt).
#pragma once

#include <gtest/gtest.h>

#include <chrono>
#include <cstddef>
#include <cstdlib>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "drivers/connection.hpp"

namespace demtrack::drivers::test_support {

using Bytes = std::vector<std::uint8_t>;

/// What every transport's testbed answers besides its devices.
class TransportTestbed {
 public:
  virtual ~TransportTestbed() = default;
  /// Called from SetUp: skips or fails the case when this testbed cannot
  /// run here (GTEST_SKIP / FAIL).
  virtual void require() {}
  /// Connection options suited to this testbed's speed.
  virtual ConnectionOptions options(std::string name, DeviceMatcher matcher) const = 0;
  /// A watchdog that fires quickly when no data comes, yet never between
  /// two reports or transfers the device sends back to back here.
  virtual std::chrono::milliseconds short_watchdog() const = 0;
  /// File descriptors this process holds for the testbed's own machinery
  /// (a mock's connections), not for the code under test: resource counts
  /// subtract them.
  virtual std::size_t harness_fds() const { return 0; }
  /// Unplug/replug cycles of the hotplug storm on this testbed: 100, unless
  /// a cycle costs so much here that 100 would not fit the tier's time.
  virtual std::size_t storm_cycles() const { return 100; }
  /// After a storm: waits until the system has handled the events the
  /// storm caused (the VM tier's udevd), so the cases after it do not wait
  /// behind them.
  virtual void settle() {}
};

/// The storm's cycles: DEMTRACK_STORM_CYCLES when set (e.g.
/// DEMTRACK_VM_GUEST_ENV=DEMTRACK_STORM_CYCLES=10 scripts/tiers/vm for a
/// quick run), else the testbed's own count.
inline std::size_t storm_cycles(const TransportTestbed& tb) {
  // NOLINTNEXTLINE(concurrency-mt-unsafe): nothing in the tests sets the environment
  const char* env = std::getenv("DEMTRACK_STORM_CYCLES");
  if (env != nullptr && *env != '\0') {
    const unsigned long n = std::strtoul(env, nullptr, 10);
    if (n > 0) return n;
  }
  return tb.storm_cycles();
}

/// A testbed by name (the parameter of a shared suite).
template <class Testbed>
struct Tier {
  std::string name;
  std::unique_ptr<Testbed> (*make)();
};

/// ctest names and failure messages show the testbed, not its bytes.
template <class Testbed>
void PrintTo(const Tier<Testbed>& t, std::ostream* os) {
  *os << t.name;
}

/// Names each instantiation after its testbed ("Kernel/HidTransport.X/uhid").
template <class T>
std::string tier_name(const ::testing::TestParamInfo<T>& info) {
  return info.param.name;
}

/// Makes the testbed before each case; its require() may skip or fail the
/// case (then GoogleTest does not run the body).
template <class Testbed>
class TestbedSuite : public ::testing::TestWithParam<Tier<Testbed>> {
 protected:
  void SetUp() override {
    tb_ = this->GetParam().make();
    tb_->require();
  }
  Testbed& tb() { return *tb_; }

 private:
  std::unique_ptr<Testbed> tb_;
};

/// The testbed type T as the base its tier's factory returns.
template <class Base, class T>
std::unique_ptr<Base> make_testbed() {
  return std::make_unique<T>();
}

}  // namespace demtrack::drivers::test_support
