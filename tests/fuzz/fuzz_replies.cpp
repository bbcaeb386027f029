// What a hostile server can send back to the application side (pack, and tilesort, which
// shares its encoders and reply readers: tessera_pack_client). Two parts of the input:
// - replies to the sync commands of the program, read by the generated pack functions and
//   the hand-written pixel and mapping commands: each command takes the next piece of the
//   input as its REPLY payload (short, long, garbage);
// - the message stream a round trip waits in (wait_for_reply): REPLY to other ids, ERROR
//   text, other message types, broken framing.
// The program must get GL's zeros or what fits in its buffers, never a write past them.

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <span>
#include <vector>

#include "fuzz_transport.h"
#include "pack_functions.h"
#include "pixel_commands.h"
#include "server_connect.h"
#include "tessera/dispatch_table.h"
#include "tessera/net/connection.h"
#include "tessera/packer/packer.h"

namespace {

using namespace tessera;

class Drop final : public packer::Sink {
 public:
  void send_commands(std::span<const std::span<const std::byte>>) override {}
};

// Replies come from the input: a u16 length, then that many bytes.
class FuzzTarget final : public pack::PackTarget {
 public:
  FuzzTarget(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  std::uint64_t next_request_id() override { return ++id_; }
  packer::ReplyReader round_trip(std::uint64_t, const char* command) override {
    packer_->flush();
    std::size_t n = 0;
    if (at_ + 2 <= size_) {
      n = data_[at_] | std::size_t{data_[at_ + 1]} << 8;
      at_ += 2;
    }
    n = std::min(n, size_ - at_);
    std::span<const std::byte> reply(reinterpret_cast<const std::byte*>(data_ + at_), n);
    at_ += n;
    return packer::ReplyReader(reply, command);
  }
  std::uint8_t byte() { return at_ < size_ ? data_[at_++] : 0; }
  std::uint32_t u32() {
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= std::uint32_t{byte()} << (8 * i);
    return v;
  }
  bool more() const { return at_ < size_; }
  std::size_t at() const { return at_; }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t at_ = 0;
  std::uint64_t id_ = 0;
};

// Every output buffer is this large and guarded by ASan's redzones past its end.
// 128: what glGetPolygonStipple writes (32x32 bits), the largest output GL fixes by itself.
constexpr std::size_t kOut = 128;

void call_one(DispatchTable& t, FuzzTarget& f) {
  std::vector<std::uint8_t> out(kOut, 0);
  void* p = out.data();
  GLenum pname = f.u32();
  switch (f.byte() % 14) {
    case 0:
      t.glGetIntegerv(pname, static_cast<GLint*>(p));
      break;
    case 1:
      t.glGetFloatv(pname, static_cast<GLfloat*>(p));
      break;
    case 2:
      t.glGetDoublev(pname, static_cast<GLdouble*>(p));
      break;
    case 3:
      t.glGetBooleanv(pname, static_cast<GLboolean*>(p));
      break;
    case 4:
      t.glGetTexParameteriv(0x0DE1, pname, static_cast<GLint*>(p));
      break;
    case 5:
      (void)t.glGetError();
      break;
    case 6:
      (void)t.glIsEnabled(pname);
      break;
    case 7: {
      GLsizei len = 0;
      t.glGetShaderInfoLog(1, kOut, &len, static_cast<GLchar*>(p));
      break;
    }
    case 8:
      t.glReadPixels(0, 0, 8, 4, 0x1908, 0x1401, p);  // 8x4 RGBA bytes: exactly kOut
      break;
    case 9:
      (void)t.glGetUniformLocation(1, "u");
      break;
    case 10:
      t.glGetTexLevelParameteriv(0x0DE1, 0, pname, static_cast<GLint*>(p));
      break;
    case 11:
      t.glSelectBuffer(kOut / 4, static_cast<GLuint*>(p));
      break;
    case 12:
      (void)t.glRenderMode(pname);
      break;
    case 13:
      t.glGetPolygonStipple(static_cast<GLubyte*>(p));  // 32x32 bits: 128 bytes
      break;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  // The first byte splits the input between the two parts.
  std::size_t split = std::min<std::size_t>(size - 1, std::size_t{data[0]} * 16);
  {
    Drop drop;
    // A small buffer: the default megabyte is a fresh mmap under ASan for every input, and
    // its page faults were most of the target's time.
    packer::Packer pk(drop, 4096);
    FuzzTarget f(data + 1, split);
    f.packer_ = &pk;
    DispatchTable t{};
    pack::install_generated(t, &f);
    pack::PixelState pixels;
    pack::install_pixel_commands(t, &f, &pixels);
    for (int i = 0; i < 64 && f.more(); ++i) call_one(t, f);
  }
  {
    net::Connection c(std::make_unique<fuzz::MemoryTransport>(data + 1 + split, size - 1 - split));
    net::Message reply;
    std::span<const std::byte> payload;
    std::string error;
    for (std::uint64_t id = 1; id < 8; ++id)
      if (!pack::wait_for_reply(c, id, &reply, &payload, &error)) break;
  }
  return 0;
}
