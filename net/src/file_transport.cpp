#include <fcntl.h>
#include <sys/uio.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>

#include "fd.h"
#include "le.h"
#include "sockets.h"
#include "tessera/net/message.h"
#include "tessera/net/transport.h"

namespace tessera::net {

namespace {

using detail::errno_text;

Status write_all(int fd, std::span<const std::span<const std::byte>> parts,
                 const std::string& what) {
  int err = detail::gather_write(
      parts, [fd](const iovec* iov, int count) { return ::writev(fd, iov, count); },
      [] { return false; });
  if (err == 0) return Status::ok();
  return Status::error("writing " + what + " failed: " + errno_text(err));
}

class RecordingWriter final : public Transport {
 public:
  RecordingWriter(UniqueFd fd, std::string path) : fd_(std::move(fd)), path_(std::move(path)) {}

  TransportKind kind() const override { return TransportKind::kFile; }
  std::string peer() const override { return "file " + path_ + " (recording)"; }
  bool is_local() const override { return true; }

  Status write(std::span<const std::span<const std::byte>> parts) override {
    if (shut_.load(std::memory_order_relaxed)) return Status::closed();
    return write_all(fd_.get(), parts, "the recording " + path_);
  }
  Status read_some(std::span<std::byte>, Deadline, std::size_t& got) override {
    got = 0;
    if (shut_.load(std::memory_order_relaxed)) return Status::closed();
    return Status::end_of_stream();
  }
  void shutdown() override { shut_.store(true); }

 private:
  UniqueFd fd_;
  std::string path_;
  std::atomic<bool> shut_{false};
};

class RecordingReader final : public Transport {
 public:
  RecordingReader(UniqueFd fd, std::string path) : fd_(std::move(fd)), path_(std::move(path)) {}

  TransportKind kind() const override { return TransportKind::kFile; }
  std::string peer() const override { return "file " + path_ + " (replay)"; }
  bool is_local() const override { return true; }

  Status write(std::span<const std::span<const std::byte>>) override {
    if (shut_.load(std::memory_order_relaxed)) return Status::closed();
    return Status::ok();
  }
  Status read_some(std::span<std::byte> buffer, Deadline, std::size_t& got) override {
    got = 0;
    for (;;) {
      if (shut_.load(std::memory_order_relaxed)) return Status::closed();
      ssize_t n = ::read(fd_.get(), buffer.data(), buffer.size());
      if (n > 0) {
        got = static_cast<std::size_t>(n);
        return Status::ok();
      }
      if (n == 0) return Status::end_of_stream();
      if (errno == EINTR) continue;
      return Status::error("reading the recording " + path_ + " failed: " + errno_text(errno));
    }
  }
  void shutdown() override { shut_.store(true); }

 private:
  UniqueFd fd_;
  std::string path_;
  std::atomic<bool> shut_{false};
};

class NullTransport final : public Transport {
 public:
  TransportKind kind() const override { return TransportKind::kNull; }
  std::string peer() const override { return "null"; }
  bool is_local() const override { return true; }
  Status write(std::span<const std::span<const std::byte>>) override {
    if (shut_.load(std::memory_order_relaxed)) return Status::closed();
    return Status::ok();
  }
  Status read_some(std::span<std::byte>, Deadline, std::size_t& got) override {
    got = 0;
    if (shut_.load(std::memory_order_relaxed)) return Status::closed();
    return Status::end_of_stream();
  }
  void shutdown() override { shut_.store(true); }

 private:
  std::atomic<bool> shut_{false};
};

std::array<std::byte, kRecordingHeaderSize> recording_header() {
  std::array<std::byte, kRecordingHeaderSize> h{};
  std::memcpy(h.data(), kRecordingMagic.data(), kRecordingMagic.size());
  le::store<std::uint32_t>(h.data() + 8, kProtocolVersion);
  le::store<std::uint32_t>(h.data() + 12, 0);
  return h;
}

}  // namespace

Result<std::unique_ptr<Transport>> create_recording(const std::string& path) {
  UniqueFd fd(::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666));
  if (!fd.valid()) {
    return Status::error("cannot create the recording " + path + ": " + errno_text(errno));
  }
  auto header = recording_header();
  std::span<const std::byte> part(header);
  if (Status s = write_all(fd.get(), std::span(&part, 1), "the recording " + path); !s.is_ok()) {
    return s;
  }
  return std::unique_ptr<Transport>(std::make_unique<RecordingWriter>(std::move(fd), path));
}

Result<std::unique_ptr<Transport>> open_recording(const std::string& path) {
  UniqueFd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
  if (!fd.valid()) {
    return Status::error("cannot open the recording " + path + ": " + errno_text(errno));
  }
  std::array<std::byte, kRecordingHeaderSize> header{};
  std::size_t got = 0;
  while (got < header.size()) {
    ssize_t n = ::read(fd.get(), header.data() + got, header.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      return Status::error("cannot read the recording " + path + ": " + errno_text(errno));
    }
    if (n == 0) break;
    got += static_cast<std::size_t>(n);
  }
  if (got < kRecordingMagic.size() ||
      std::memcmp(header.data(), kRecordingMagic.data(), kRecordingMagic.size()) != 0) {
    return Status::error(path + " is not a Tessera recording (it does not start with \"" +
                         std::string(kRecordingMagic) + "\")");
  }
  if (got < header.size()) {
    return Status::error("the recording " + path + " is truncated inside its file header");
  }
  auto version = le::load<std::uint32_t>(header.data() + 8);
  if (version != kProtocolVersion) {
    return Status::error("the recording " + path + " is of protocol version " +
                         std::to_string(version) + "; this build reads version " +
                         std::to_string(kProtocolVersion));
  }
  auto flags = le::load<std::uint32_t>(header.data() + 12);
  if (flags != 0) {
    return Status::error("the recording " + path + " has unknown file flags " +
                         std::to_string(flags));
  }
  return std::unique_ptr<Transport>(std::make_unique<RecordingReader>(std::move(fd), path));
}

std::unique_ptr<Transport> make_null_transport() {
  return std::make_unique<NullTransport>();
}

}  // namespace tessera::net
