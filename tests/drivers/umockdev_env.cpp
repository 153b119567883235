#include "tests/drivers/umockdev_env.hpp"

#include <dlfcn.h>
#include <fcntl.h>
#include <link.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace demtrack::test {
namespace {

constexpr const char* kMarker = "DEMTRACK_UMOCKDEV_CHILD";

std::string find_loaded(const char* needle) {
  std::string found;
  struct Ctx {
    const char* needle;
    std::string* out;
  } ctx{needle, &found};
  dl_iterate_phdr(
      [](dl_phdr_info* info, size_t, void* data) {
        auto* c = static_cast<Ctx*>(data);
        if (info->dlpi_name && std::strstr(info->dlpi_name, c->needle)) {
          *c->out = info->dlpi_name;
          return 1;
        }
        return 0;
      },
      &ctx);
  return found;
}

// Runs before main() (and before GoogleTest lists tests for ctest), while
// the process has one thread: the environment functions are safe here.
// NOLINTBEGIN(concurrency-mt-unsafe)
__attribute__((constructor)) void reexec_under_umockdev() {
  if (umockdev_preloaded()) return;
  if (std::getenv(kMarker) != nullptr) {
    std::fprintf(stderr, "umockdev_env: re-exec did not preload libumockdev-preload.so.0\n");
    return;
  }
  std::string preload;
  const std::string asan = find_loaded("libasan");
  if (!asan.empty()) {
    preload = asan + ":";
    const char* old_opts = std::getenv("ASAN_OPTIONS");
    std::string opts = old_opts != nullptr ? old_opts : "";
    opts += (opts.empty() ? "" : ":");
    opts += "verify_asan_link_order=0";
    setenv("ASAN_OPTIONS", opts.c_str(), 1);
  }
  preload += "libumockdev-preload.so.0";
  if (const char* old = std::getenv("LD_PRELOAD"); old && *old) preload += std::string(":") + old;
  setenv("LD_PRELOAD", preload.c_str(), 1);
  setenv(kMarker, "1", 1);

  std::ifstream cmd("/proc/self/cmdline", std::ios::binary);
  std::string all((std::istreambuf_iterator<char>(cmd)), std::istreambuf_iterator<char>());
  std::vector<std::string> args;
  for (std::size_t start = 0; start < all.size();) {
    const std::size_t end = all.find('\0', start);
    args.push_back(all.substr(start, end - start));
    if (end == std::string::npos) break;
    start = end + 1;
  }
  std::vector<char*> argv;
  argv.reserve(args.size() + 1);
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  execv("/proc/self/exe", argv.data());
  std::perror("umockdev_env: execv");
}
// NOLINTEND(concurrency-mt-unsafe)

}  // namespace

bool umockdev_preloaded() {
  // NOLINTNEXTLINE(concurrency-mt-unsafe): nothing in the tests sets the environment
  const char* p = std::getenv("LD_PRELOAD");
  return p && std::strstr(p, "libumockdev-preload") && !find_loaded("libumockdev-preload").empty();
}

}  // namespace demtrack::test

namespace {

using fstat_fn = int (*)(int, struct stat*);
using fstat64_fn = int (*)(int, struct stat64*);

// For an fd that resolves into $UMOCKDEV_DIR/dev/..., the logical path
// ("/dev/hidraw0") whose stat() umockdev does fake; empty otherwise.
std::string logical_dev_path(int fd) {
  // NOLINTNEXTLINE(concurrency-mt-unsafe): nothing in the tests sets the environment
  const char* root = std::getenv("UMOCKDEV_DIR");
  if (!root || !*root) return {};
  char link[64];
  std::snprintf(link, sizeof link, "/proc/self/fd/%d", fd);
  char target[4096];
  const ssize_t n = readlink(link, target, sizeof target - 1);
  if (n <= 0) return {};
  target[n] = '\0';
  const std::string t(target);
  const std::string prefix = std::string(root) + "/dev/";
  if (t.compare(0, prefix.size(), prefix) != 0) return {};
  return t.substr(std::string(root).size());
}

}  // namespace

namespace {

// umockdev fakes stat() but not fstat(): copy the node type and device
// number of the logical /dev path onto what the real fstat returned.
template <typename Stat>
int patch_from_logical(int fd, Stat* st, int rc) {
  if (rc != 0) return rc;
  const std::string logical = logical_dev_path(fd);
  struct stat fake {};
  if (!logical.empty() && stat(logical.c_str(), &fake) == 0) {
    st->st_mode = fake.st_mode;
    st->st_rdev = fake.st_rdev;
  }
  return rc;
}

}  // namespace

extern "C" int fstat(int fd, struct stat* st) noexcept {
  static auto real = reinterpret_cast<fstat_fn>(dlsym(RTLD_NEXT, "fstat"));
  if (!real) return -1;
  return patch_from_logical(fd, st, real(fd, st));
}

extern "C" int fstat64(int fd, struct stat64* st) noexcept {
  static auto real = reinterpret_cast<fstat64_fn>(dlsym(RTLD_NEXT, "fstat64"));
  if (!real) return -1;
  return patch_from_logical(fd, st, real(fd, st));
}

namespace demtrack::test {

std::size_t umockdev_ioctl_connection_fds() {
  // NOLINTNEXTLINE(concurrency-mt-unsafe): nothing in the tests sets the environment
  const char* root = std::getenv("UMOCKDEV_DIR");
  if (!root || !*root) return 0;
  const std::string prefix = std::string(root) + "/ioctl/";
  // Inodes of connected sockets bound under $UMOCKDEV_DIR/ioctl/: the
  // server ends (accepted sockets carry their listener's path).
  std::set<unsigned long> server_ends;
  std::ifstream unix_sockets("/proc/net/unix");
  std::string line;
  std::getline(unix_sockets, line);  // header
  while (std::getline(unix_sockets, line)) {
    std::istringstream in(line);
    std::string num, refs, protocol, flags, type, state, path;
    unsigned long inode = 0;
    in >> num >> refs >> protocol >> flags >> type >> state >> inode >> path;
    if (state == "03" && path.compare(0, prefix.size(), prefix) == 0) server_ends.insert(inode);
  }
  std::size_t servers = 0;
  std::error_code ec;
  for (std::filesystem::directory_iterator it("/proc/self/fd", ec), end; !ec && it != end;
       it.increment(ec)) {
    std::error_code link_ec;
    const std::string target = std::filesystem::read_symlink(it->path(), link_ec).string();
    constexpr std::string_view kSocket = "socket:[";
    if (link_ec || target.compare(0, kSocket.size(), kSocket) != 0) continue;
    const unsigned long inode = std::strtoul(target.c_str() + kSocket.size(), nullptr, 10);
    if (server_ends.count(inode) != 0) ++servers;
  }
  // Each server end held here has its client end here too.
  return 2 * servers;
}

std::string umockdev_hex(const std::vector<std::uint8_t>& bytes) {
  static constexpr char kDigits[] = "0123456789ABCDEF";
  std::string s;
  s.reserve(bytes.size() * 2);
  for (const std::uint8_t v : bytes) {
    s += kDigits[v >> 4];
    s += kDigits[v & 0x0f];
  }
  return s;
}

}  // namespace demtrack::test
