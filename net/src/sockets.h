#pragma once

#include <sys/socket.h>
#include <sys/uio.h>

#include <algorithm>
#include <cerrno>
#include <cstddef>
#include <span>
#include <string>

#include "fd.h"
#include "tessera/net/status.h"
#include "tessera/net/transport.h"

// Socket helpers shared by the transports and the listener.
namespace tessera::net::detail {

std::string errno_text(int err);

// Writes all of `parts` through `write_fn` (ssize_t(const iovec*, int count), like writev),
// resuming after short writes and EINTR. `stop` is asked before each call. Returns 0, or the
// errno of the failed call, or -1 when `stop` said so.
template <typename WriteFn, typename StopFn>
int gather_write(std::span<const std::span<const std::byte>> parts, WriteFn&& write_fn,
                 StopFn&& stop) {
  // IOV_MAX is 1024; a batch on the stack is plenty for a header, a command buffer and a few
  // bulk arrays, and longer lists just take more calls.
  constexpr std::size_t kBatch = 64;
  iovec iov[kBatch];
  std::size_t part = 0;
  std::size_t offset = 0;  // into parts[part]
  for (;;) {
    while (part < parts.size() && parts[part].size() == offset) {
      ++part;
      offset = 0;
    }
    if (part == parts.size()) return 0;
    if (stop()) return -1;
    int count = 0;
    for (std::size_t i = part; i < parts.size() && count < static_cast<int>(kBatch); ++i) {
      std::size_t skip = i == part ? offset : 0;
      if (parts[i].size() == skip) continue;
      iov[count].iov_base = const_cast<std::byte*>(parts[i].data() + skip);
      iov[count].iov_len = parts[i].size() - skip;
      ++count;
    }
    ssize_t n = write_fn(iov, count);
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    auto left = static_cast<std::size_t>(n);
    while (left > 0) {
      std::size_t here = std::min(left, parts[part].size() - offset);
      left -= here;
      offset += here;
      if (offset == parts[part].size()) {
        ++part;
        offset = 0;
      }
    }
  }
}
// "127.0.0.1:7000", "[::1]:7000".
std::string sockaddr_text(const sockaddr* addr, socklen_t len);
bool is_loopback(const sockaddr* addr);
// Milliseconds left until `deadline` for poll(2): -1 for none, 0 once it has passed.
int poll_timeout(Deadline deadline);
// poll(2) on one descriptor, retrying on EINTR with the time that is left. Returns the
// revents, 0 on timeout, -1 with errno on failure.
int poll_one(int fd, short events, Deadline deadline);
// Sets TCP_NODELAY and makes the descriptor of a tcp connection a Transport.
std::unique_ptr<Transport> make_tcp_transport(UniqueFd fd);
// A unix connection's peer, with its pid when the kernel tells it (SO_PEERCRED).
std::unique_ptr<Transport> make_unix_transport(UniqueFd fd, const std::string& path);

}  // namespace tessera::net::detail
