// Tier-1 mock environment for the drivers tests (HIL-VM.md): linking
// umockdev_env.cpp into a test binary makes it
//  - re-exec itself under LD_PRELOAD=libumockdev-preload.so.0 before main()
//    when it is not already preloaded, so ctest can run it directly
//    (under ASan, libasan is preloaded first and
//    verify_asan_link_order=0 is added to ASAN_OPTIONS);
//  - interpose fstat(), which umockdev 0.17 does not fake but hidapi 0.13
//    uses, so fds on emulated nodes report the emulated st_mode/st_rdev.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace demtrack::test {

/// True when the process runs under libumockdev-preload.
bool umockdev_preloaded();

/// File descriptors of this process that are umockdev's ioctl connections:
/// the preload's client socket and the testbed's accepted server socket of
/// each (both ends live in the test process). umockdev 0.17 sometimes
/// keeps such a pair open after the emulated node's fd was closed, so a
/// hotplug storm subtracts them: the code under test holds none of them,
/// and what it does hold (the node's fd itself) is still counted.
std::size_t umockdev_ioctl_connection_fds();

/// Upper-case hex without separators, as umockdev's device-description
/// format ("H: descriptors=...") wants binary attributes.
std::string umockdev_hex(const std::vector<std::uint8_t>& bytes);

}  // namespace demtrack::test
