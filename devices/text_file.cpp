#include "devices/text_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <system_error>

namespace demtrack {

namespace {

// What a non-regular file is, for the message.
const char* file_kind(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a file";
}

// Closes the descriptor on every path out.
class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }

 private:
  int fd_;
};

}  // namespace

std::string byte_size_text(std::uint64_t bytes) {
  if (bytes >= kMiB && bytes % kMiB == 0) return std::to_string(bytes / kMiB) + " MiB";
  return std::to_string(bytes) + " bytes";
}

std::optional<std::string> read_text_file(const std::string& path, std::uint64_t max_bytes,
                                          std::string& error) {
  // O_NONBLOCK: opening a FIFO must not wait for a writer; fstat then
  // refuses it like every other file that is not a regular one.
  const Fd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY | O_NONBLOCK));
  if (fd.get() < 0) {
    error = "cannot open file";
    return std::nullopt;
  }
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0) {
    error = "cannot read file: " + std::generic_category().message(errno);
    return std::nullopt;
  }
  if (!S_ISREG(st.st_mode)) {
    error = std::string("not a regular file (") + file_kind(st.st_mode) + ")";
    return std::nullopt;
  }
  const auto too_large = [&](std::uint64_t size) {
    error = "larger than " + byte_size_text(max_bytes) + " (" + std::to_string(size) + " bytes)";
    return std::nullopt;
  };
  const auto size = static_cast<std::uint64_t>(st.st_size);
  if (size > max_bytes) return too_large(size);
  // Read to the end, not to st_size: a file that grows meanwhile is read
  // only up to one byte past the cap, then refused.
  std::string text;
  text.reserve(static_cast<std::size_t>(size));
  std::array<char, 65536> buf{};
  for (;;) {
    const ssize_t n = ::read(fd.get(), buf.data(), buf.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      error = "cannot read file: " + std::generic_category().message(errno);
      return std::nullopt;
    }
    if (n == 0) break;
    text.append(buf.data(), static_cast<std::size_t>(n));
    if (text.size() > max_bytes) return too_large(text.size());
  }
  return text;
}

}  // namespace demtrack
