// What the status and control sockets share: a Unix-domain stream
// socket's address, connecting, sending and reading an answer to its end.
#pragma once

#include <sys/un.h>

#include <optional>
#include <string>
#include <string_view>

namespace demtrack::daemon {

/// strerror text for errno value `e`.
std::string errno_text(int e);

/// `addr` for `path`; false with `error` naming `what` ("status socket")
/// when the path is empty or too long for sun_path.
bool make_unix_address(const std::string& path, std::string_view what, sockaddr_un& addr,
                       std::string& error);

/// 0 with `fd` connected, else connect()'s errno with `fd` = −1.
int connect_unix(const sockaddr_un& addr, int& fd);

/// Sends all of `data` with MSG_NOSIGNAL: a peer that hung up must not
/// kill the daemon. False on an error.
bool send_all(int fd, std::string_view data);

/// Reads `fd` until the peer closes it, each wait at most `timeout_ms`;
/// the answer without its final newline. nullopt with `error` ("no
/// <what> from '<path>' within … ms", or the read's error) otherwise.
/// Closes `fd` in every case.
std::optional<std::string> read_to_end(int fd, const std::string& path, std::string_view what,
                                       int timeout_ms, std::string& error);

}  // namespace demtrack::daemon
