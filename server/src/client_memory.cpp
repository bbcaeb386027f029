#include "client_memory.h"

#include <algorithm>
#include <limits>

#include "tessera/log.h"

namespace tessera::server {
namespace {

constexpr GLenum kOutOfMemory = 0x0505;
constexpr GLenum kTextureCubeMap = 0x8513, kCubeMapPositiveX = 0x8515, kCubeMapNegativeZ = 0x851A;
constexpr GLenum kTextureCubeMapArray = 0x9009;
constexpr GLenum kRenderbuffer = 0x8D41, kRenderbufferBinding = 0x8CA7;
constexpr GLenum kTextureTarget = 0x1006;

// Saturating, so that a hostile size reads as "too big" rather than wrapping to small.
std::uint64_t mul(std::uint64_t a, std::uint64_t b) {
  std::uint64_t r = 0;
  return __builtin_mul_overflow(a, b, &r) ? std::numeric_limits<std::uint64_t>::max() : r;
}
std::uint64_t add(std::uint64_t a, std::uint64_t b) {
  std::uint64_t r = 0;
  return __builtin_add_overflow(a, b, &r) ? std::numeric_limits<std::uint64_t>::max() : r;
}
std::uint64_t extent(GLsizei v) {
  return v > 0 ? static_cast<std::uint64_t>(v) : 0;
}

// The binding query of a texture target; 0 for a proxy or an unknown target (nothing to
// charge: a proxy allocates nothing, an unknown target is GL's error).
GLenum texture_binding(GLenum target) {
  switch (target) {
    case 0x0DE0:
      return 0x8068;  // 1D
    case 0x0DE1:
      return 0x8069;  // 2D
    case 0x806F:
      return 0x806A;  // 3D
    case 0x84F5:
      return 0x84F6;  // RECTANGLE
    case 0x8513:
      return 0x8514;  // CUBE_MAP
    case 0x8C18:
      return 0x8C1C;  // 1D_ARRAY
    case 0x8C1A:
      return 0x8C1D;  // 2D_ARRAY
    case 0x9009:
      return 0x900A;  // CUBE_MAP_ARRAY
    case 0x9100:
      return 0x9104;  // 2D_MULTISAMPLE
    case 0x9102:
      return 0x9105;  // 2D_MULTISAMPLE_ARRAY
    case 0x8D65:
      return 0x8D67;  // EXTERNAL_OES
    default:
      if (target >= kCubeMapPositiveX && target <= kCubeMapNegativeZ) return 0x8514;
      return 0;
  }
}

GLenum buffer_binding(GLenum target) {
  switch (target) {
    case 0x8892:
      return 0x8894;  // ARRAY_BUFFER
    case 0x8893:
      return 0x8895;  // ELEMENT_ARRAY_BUFFER
    case 0x88EB:
      return 0x88ED;  // PIXEL_PACK_BUFFER
    case 0x88EC:
      return 0x88EF;  // PIXEL_UNPACK_BUFFER
    case 0x8A11:
      return 0x8A28;  // UNIFORM_BUFFER
    case 0x8C2A:
      return 0x8C2A;  // TEXTURE_BUFFER (its binding query has the same enum)
    case 0x8C8E:
      return 0x8C8F;  // TRANSFORM_FEEDBACK_BUFFER
    case 0x8F36:
      return 0x8F36;  // COPY_READ_BUFFER
    case 0x8F37:
      return 0x8F37;  // COPY_WRITE_BUFFER
    case 0x8F3F:
      return 0x8F43;  // DRAW_INDIRECT_BUFFER
    case 0x90D2:
      return 0x90D3;  // SHADER_STORAGE_BUFFER
    case 0x90EE:
      return 0x90EF;  // DISPATCH_INDIRECT_BUFFER
    case 0x9192:
      return 0x9193;  // QUERY_BUFFER
    case 0x92C0:
      return 0x92C1;  // ATOMIC_COUNTER_BUFFER
    default:
      return 0;
  }
}

// Targets whose third extent is layers (or faces), not halved from level to level.
bool layered(GLenum target) {
  return target == 0x8C18 || target == 0x8C1A || target == kTextureCubeMapArray || target == 0x9102;
}

std::string mib(std::uint64_t bytes) {
  return std::to_string(bytes >> 20) + " MiB";
}

}  // namespace

std::uint64_t ClientMemory::texel_bytes(GLenum f) {
  switch (f) {
    // One byte: 8-bit single channels, stencil.
    case 0x8229:
    case 0x8231:
    case 0x8232:
    case 0x8F94:
    case 0x803C:
    case 0x8040:
    case 0x804B:
    case 0x8D48:
      return 1;
    // Two: 8-bit pairs, 16-bit single channels, 16-bit packed colours and depth.
    case 0x822B:
    case 0x8237:
    case 0x8238:
    case 0x8F95:
    case 0x822A:
    case 0x822D:
    case 0x8233:
    case 0x8234:
    case 0x8F98:
    case 0x8045:
    case 0x81A5:
    case 0x8D62:
    case 0x8056:
    case 0x8057:
    case 0x803E:
    case 0x8042:
      return 2;
    // Eight: 16 bits x 3 or 4 (Mesa pads RGB16 to four), 32 bits x 2, depth32f + stencil.
    case 0x805B:
    case 0x881A:
    case 0x8D88:
    case 0x8D76:
    case 0x8054:
    case 0x881B:
    case 0x8D89:
    case 0x8D77:
    case 0x8230:
    case 0x823B:
    case 0x823C:
    case 0x8CAD:
    case 0x8F9B:
    case 0x8F9A:
    case 0x805A:
    case 0x8047:
      return 8;
    // Sixteen: 32 bits x 3 or 4.
    case 0x8814:
    case 0x8D82:
    case 0x8D70:
    case 0x8815:
    case 0x8D83:
    case 0x8D71:
      return 16;
    // Four: RGBA8 and its kin, 10/11-bit packed, 16 bits x 2, 32-bit singles, depth 24/32,
    // the unsized formats (which Mesa keeps as four bytes), and everything not listed (the
    // compressed formats among them, which take less).
    default:
      return 4;
  }
}

ClientMemory::ClientMemory(std::uint64_t cap, const DispatchTable& head,
                           unpacker::StreamErrors* errors, std::string client)
    : cap_(cap), head_(head), errors_(errors), client_(std::move(client)) {}

template <class R, class... A, auto M, class Rule>
struct ClientMemory::Thunk<Slot<R, A...>, M, Rule> {
  static R call(void* s, A... a) {
    auto* m = static_cast<ClientMemory*>(s);
    if (m->passing_ || Rule{}(*m, a...)) return (m->head_.*M)(a...);
    return R();
  }
};

template <auto M, class Rule>
void ClientMemory::hook(DispatchTable& t) {
  using S = std::remove_reference_t<decltype(t.*M)>;
  t.*M = S{&Thunk<S, M, Rule>::call, this};
}

void ClientMemory::install(DispatchTable& t) {
  using T = DispatchTable;
  using M = ClientMemory;
  // The image calls, by how many extents they have; `auto` takes both the GLint and the
  // GLenum internal format that the extension spellings use.
  using Image1D =
      decltype([](M& m, GLenum tg, GLint l, auto f, GLsizei w, GLint, GLenum, GLenum, const void*) {
        return m.tex_image(tg, l, f, w, 1, 1, 1, "glTexImage1D");
      });
  using Image2D =
      decltype([](M& m, GLenum tg, GLint l, auto f, GLsizei w, GLsizei h, GLint, GLenum, GLenum,
                  const void*) { return m.tex_image(tg, l, f, w, h, 1, 1, "glTexImage2D"); });
  using Image3D = decltype(
      [](M& m, GLenum tg, GLint l, auto f, GLsizei w, GLsizei h, GLsizei d, GLint, GLenum, GLenum,
         const void*) { return m.tex_image(tg, l, f, w, h, d, 1, "glTexImage3D"); });
  hook<&T::glTexImage1D, Image1D>(t);
  hook<&T::glTexImage2D, Image2D>(t);
  hook<&T::glTexImage3D, Image3D>(t);
  hook<&T::glTexImage3DEXT, Image3D>(t);
  using Copy1D = decltype([](M& m, GLenum tg, GLint l, GLenum f, GLint, GLint, GLsizei w, GLint) {
    return m.tex_image(tg, l, f, w, 1, 1, 1, "glCopyTexImage1D");
  });
  using Copy2D =
      decltype([](M& m, GLenum tg, GLint l, GLenum f, GLint, GLint, GLsizei w, GLsizei h, GLint) {
        return m.tex_image(tg, l, f, w, h, 1, 1, "glCopyTexImage2D");
      });
  hook<&T::glCopyTexImage1D, Copy1D>(t);
  hook<&T::glCopyTexImage2D, Copy2D>(t);
  hook<&T::glCopyTexImage1DEXT, Copy1D>(t);
  hook<&T::glCopyTexImage2DEXT, Copy2D>(t);
  using Compressed1D =
      decltype([](M& m, GLenum tg, GLint l, GLenum, GLsizei, GLint, GLsizei n, const void*) {
        return m.compressed_image(tg, l, n, "glCompressedTexImage1D");
      });
  using Compressed2D =
      decltype([](M& m, GLenum tg, GLint l, GLenum, GLsizei, GLsizei, GLint, GLsizei n,
                  const void*) { return m.compressed_image(tg, l, n, "glCompressedTexImage2D"); });
  using Compressed3D =
      decltype([](M& m, GLenum tg, GLint l, GLenum, GLsizei, GLsizei, GLsizei, GLint, GLsizei n,
                  const void*) { return m.compressed_image(tg, l, n, "glCompressedTexImage3D"); });
  hook<&T::glCompressedTexImage1D, Compressed1D>(t);
  hook<&T::glCompressedTexImage2D, Compressed2D>(t);
  hook<&T::glCompressedTexImage3D, Compressed3D>(t);
  hook<&T::glCompressedTexImage1DARB, Compressed1D>(t);
  hook<&T::glCompressedTexImage2DARB, Compressed2D>(t);
  hook<&T::glCompressedTexImage3DARB, Compressed3D>(t);
  using Multisample2D =
      decltype([](M& m, GLenum tg, GLsizei s, GLenum f, GLsizei w, GLsizei h, GLboolean) {
        return m.tex_image(tg, 0, f, w, h, 1, s, "glTexImage2DMultisample");
      });
  using Multisample3D = decltype(
      [](M& m, GLenum tg, GLsizei s, GLenum f, GLsizei w, GLsizei h, GLsizei d, GLboolean) {
        return m.tex_image(tg, 0, f, w, h, d, s, "glTexImage3DMultisample");
      });
  hook<&T::glTexImage2DMultisample, Multisample2D>(t);
  hook<&T::glTexImage3DMultisample, Multisample3D>(t);

  // Immutable storage: every level at once, on the bound texture or the one named.
  using Storage1D = decltype([](M& m, GLenum tg, GLsizei n, GLenum f, GLsizei w) {
    return m.tex_storage(tg, 0, n, f, w, 1, 1, 1, "glTexStorage1D");
  });
  using Storage2D = decltype([](M& m, GLenum tg, GLsizei n, GLenum f, GLsizei w, GLsizei h) {
    return m.tex_storage(tg, 0, n, f, w, h, 1, 1, "glTexStorage2D");
  });
  using Storage3D =
      decltype([](M& m, GLenum tg, GLsizei n, GLenum f, GLsizei w, GLsizei h, GLsizei d) {
        return m.tex_storage(tg, 0, n, f, w, h, d, 1, "glTexStorage3D");
      });
  using StorageMS2D =
      decltype([](M& m, GLenum tg, GLsizei s, GLenum f, GLsizei w, GLsizei h, GLboolean) {
        return m.tex_storage(tg, 0, 1, f, w, h, 1, s, "glTexStorage2DMultisample");
      });
  using StorageMS3D = decltype(
      [](M& m, GLenum tg, GLsizei s, GLenum f, GLsizei w, GLsizei h, GLsizei d, GLboolean) {
        return m.tex_storage(tg, 0, 1, f, w, h, d, s, "glTexStorage3DMultisample");
      });
  hook<&T::glTexStorage1D, Storage1D>(t);
  hook<&T::glTexStorage2D, Storage2D>(t);
  hook<&T::glTexStorage3D, Storage3D>(t);
  hook<&T::glTexStorage1DEXT, Storage1D>(t);
  hook<&T::glTexStorage2DEXT, Storage2D>(t);
  hook<&T::glTexStorage3DEXT, Storage3D>(t);
  hook<&T::glTexStorage2DMultisample, StorageMS2D>(t);
  hook<&T::glTexStorage3DMultisample, StorageMS3D>(t);
  using TexStorage1D = decltype([](M& m, GLuint x, GLsizei n, GLenum f, GLsizei w) {
    return m.tex_storage(0, x, n, f, w, 1, 1, 1, "glTextureStorage1D");
  });
  using TexStorage2D = decltype([](M& m, GLuint x, GLsizei n, GLenum f, GLsizei w, GLsizei h) {
    return m.tex_storage(0, x, n, f, w, h, 1, 1, "glTextureStorage2D");
  });
  using TexStorage3D =
      decltype([](M& m, GLuint x, GLsizei n, GLenum f, GLsizei w, GLsizei h, GLsizei d) {
        return m.tex_storage(0, x, n, f, w, h, d, 1, "glTextureStorage3D");
      });
  using TexStorageMS2D =
      decltype([](M& m, GLuint x, GLsizei s, GLenum f, GLsizei w, GLsizei h, GLboolean) {
        return m.tex_storage(0, x, 1, f, w, h, 1, s, "glTextureStorage2DMultisample");
      });
  using TexStorageMS3D =
      decltype([](M& m, GLuint x, GLsizei s, GLenum f, GLsizei w, GLsizei h, GLsizei d, GLboolean) {
        return m.tex_storage(0, x, 1, f, w, h, d, s, "glTextureStorage3DMultisample");
      });
  hook<&T::glTextureStorage1D, TexStorage1D>(t);
  hook<&T::glTextureStorage2D, TexStorage2D>(t);
  hook<&T::glTextureStorage3D, TexStorage3D>(t);
  hook<&T::glTextureStorage2DMultisample, TexStorageMS2D>(t);
  hook<&T::glTextureStorage3DMultisample, TexStorageMS3D>(t);
  using Mipmap = decltype([](M& m, GLenum tg) { return m.generate_mipmap(tg, 0); });
  using TexMipmap = decltype([](M& m, GLuint x) { return m.generate_mipmap(0, x); });
  hook<&T::glGenerateMipmap, Mipmap>(t);
  hook<&T::glGenerateMipmapEXT, Mipmap>(t);
  hook<&T::glGenerateTextureMipmap, TexMipmap>(t);

  // Buffer stores.
  using Data = decltype([](M& m, GLenum tg, auto size, const void*, GLenum) {
    return m.buffer_store(tg, 0, size, "glBufferData");
  });
  using Storage = decltype([](M& m, GLenum tg, GLsizeiptr size, const void*, GLbitfield) {
    return m.buffer_store(tg, 0, size, "glBufferStorage");
  });
  using NamedData = decltype([](M& m, GLuint b, GLsizeiptr size, const void*, GLenum) {
    return m.buffer_store(0, b, size, "glNamedBufferData");
  });
  using NamedStorage = decltype([](M& m, GLuint b, GLsizeiptr size, const void*, GLbitfield) {
    return m.buffer_store(0, b, size, "glNamedBufferStorage");
  });
  hook<&T::glBufferData, Data>(t);
  hook<&T::glBufferDataARB, Data>(t);
  hook<&T::glBufferStorage, Storage>(t);
  hook<&T::glBufferStorageEXT, Storage>(t);
  hook<&T::glNamedBufferData, NamedData>(t);
  hook<&T::glNamedBufferDataEXT, NamedData>(t);
  hook<&T::glNamedBufferStorage, NamedStorage>(t);
  hook<&T::glNamedBufferStorageEXT, NamedStorage>(t);

  // Renderbuffers.
  using Rb = decltype([](M& m, GLenum tg, GLenum f, GLsizei w, GLsizei h) {
    return tg != kRenderbuffer ||
           m.renderbuffer_store(0, true, f, w, h, 1, "glRenderbufferStorage");
  });
  using RbMS = decltype([](M& m, GLenum tg, GLsizei s, GLenum f, GLsizei w, GLsizei h) {
    return tg != kRenderbuffer ||
           m.renderbuffer_store(0, true, f, w, h, s, "glRenderbufferStorageMultisample");
  });
  using NamedRb = decltype([](M& m, GLuint rb, GLenum f, GLsizei w, GLsizei h) {
    return m.renderbuffer_store(rb, false, f, w, h, 1, "glNamedRenderbufferStorage");
  });
  using NamedRbMS = decltype([](M& m, GLuint rb, GLsizei s, GLenum f, GLsizei w, GLsizei h) {
    return m.renderbuffer_store(rb, false, f, w, h, s, "glNamedRenderbufferStorageMultisample");
  });
  hook<&T::glRenderbufferStorage, Rb>(t);
  hook<&T::glRenderbufferStorageEXT, Rb>(t);
  hook<&T::glRenderbufferStorageMultisample, RbMS>(t);
  hook<&T::glRenderbufferStorageMultisampleEXT, RbMS>(t);
  hook<&T::glNamedRenderbufferStorage, NamedRb>(t);
  hook<&T::glNamedRenderbufferStorageMultisample, NamedRbMS>(t);

  // Deleting gives the charges back; the call always goes on to GL.
  using DelTex = decltype([](M& m, GLsizei n, const GLuint* names) {
    m.release(Kind::kTexture, n, names);
    return true;
  });
  using DelBuf = decltype([](M& m, GLsizei n, const GLuint* names) {
    m.release(Kind::kBuffer, n, names);
    return true;
  });
  using DelRb = decltype([](M& m, GLsizei n, const GLuint* names) {
    m.release(Kind::kRenderbuffer, n, names);
    return true;
  });
  hook<&T::glDeleteTextures, DelTex>(t);
  hook<&T::glDeleteTexturesEXT, DelTex>(t);
  hook<&T::glDeleteBuffers, DelBuf>(t);
  hook<&T::glDeleteBuffersARB, DelBuf>(t);
  hook<&T::glDeleteRenderbuffers, DelRb>(t);
  hook<&T::glDeleteRenderbuffersEXT, DelRb>(t);
}

void ClientMemory::context_created(GLuint ctx, GLuint share) {
  auto it = share ? group_of_.find(share) : group_of_.end();
  group_of_[ctx] = it != group_of_.end() ? it->second : ctx;
}

void ClientMemory::context_destroyed(GLuint ctx) {
  auto it = group_of_.find(ctx);
  if (it == group_of_.end()) return;
  GLuint g = it->second;
  group_of_.erase(it);
  if (current_ == ctx) current_ = 0;
  for (const auto& [c, other] : group_of_)
    if (other == g) return;  // the group lives on in another context
  for (auto i = held_.lower_bound(Key{g, Kind::kTexture, 0, 0});
       i != held_.end() && i->first.group == g;) {
    used_ -= i->second;
    i = held_.erase(i);
  }
}

GLuint ClientMemory::group() const {
  auto it = group_of_.find(current_);
  return it == group_of_.end() ? 0 : it->second;
}

void ClientMemory::keep_program_error() {
  if (GLenum e = head_.glGetError(); e) raise(e);
}

void ClientMemory::raise(GLenum e) {
  if (errors_ &&
      std::find(errors_->pending.begin(), errors_->pending.end(), e) == errors_->pending.end())
    errors_->pending.push_back(e);
}

long ClientMemory::bound(GLenum binding) {
  keep_program_error();
  GLint name = 0;
  head_.glGetIntegerv(binding, &name);
  if (head_.glGetError()) return -1;
  return name;
}

std::uint64_t ClientMemory::held(const Key& key, bool whole) const {
  if (whole) return object_bytes(key.group, key.kind, key.name, false);
  auto it = held_.find(key);
  return it == held_.end() ? 0 : it->second;
}

bool ClientMemory::over_cap(const Key& key, std::uint64_t bytes, bool whole) const {
  return add(used_ - held(key, whole), bytes) > cap_;
}

bool ClientMemory::beyond_limits(GLenum target, GLsizei w, GLsizei h, GLsizei d) {
  // GL's own limits come first: a size past them is the program's GL_INVALID_VALUE, which GL
  // raises without allocating (piglit's teximage-errors asks for exactly that).
  auto limit = [&](GLenum pname) {
    long v = bound(pname);  // a limit the context lacks limits nothing
    return v < 0 ? GLsizei{0x7FFFFFFF} : static_cast<GLsizei>(v);
  };
  if (target == kRenderbuffer) return std::max(w, h) > limit(0x84E8);  // MAX_RENDERBUFFER_SIZE
  if (target == 0x806F) return std::max({w, h, d}) > limit(0x8073);    // MAX_3D_TEXTURE_SIZE
  if (std::max(w, h) > limit(0x0D33)) return true;                     // MAX_TEXTURE_SIZE
  return layered(target) && d > limit(0x88FF);                         // MAX_ARRAY_TEXTURE_LAYERS
}

bool ClientMemory::charge(const Key& key, std::uint64_t bytes, bool whole, const char* call) {
  const std::uint64_t old = held(key, whole);
  if (over_cap(key, bytes, whole)) {
    ++refusals_;
    raise(kOutOfMemory);
    // A program that retries every frame must not fill the log.
    if (refusals_ <= 8) {
      std::string size = bytes == std::numeric_limits<std::uint64_t>::max()
                             ? std::string("more than 2^64 bytes")
                             : std::to_string(bytes) + " bytes";
      log_warn(client_ + ": " + call + ": GL_OUT_OF_MEMORY: " + size + " more would take its " +
               "objects on this server past its cap of " + mib(cap_) + " (client_memory_mb; " +
               mib(used_) + " in use); the call was not made");
    }
    return false;
  }
  if (whole) {
    erase_object(key.group, key.kind, key.name);
  } else if (old) {
    held_.erase(key);
    used_ -= old;
  }
  if (bytes) held_[key] = bytes;
  used_ += bytes;
  return true;
}

std::uint64_t ClientMemory::object_bytes(GLuint g, Kind kind, GLuint name, bool level0_only) const {
  std::uint64_t sum = 0;
  for (auto i = held_.lower_bound(Key{g, kind, name, 0});
       i != held_.end() && i->first.group == g && i->first.kind == kind && i->first.name == name;
       ++i) {
    if (level0_only && i->first.part >= 8 && i->first.part != kWholeStorage) continue;
    if (level0_only && i->first.part == kWholeStorage) continue;  // immutable: has its levels
    sum = add(sum, i->second);
  }
  return sum;
}

void ClientMemory::erase_object(GLuint g, Kind kind, GLuint name) {
  auto i = held_.lower_bound(Key{g, kind, name, 0});
  while (i != held_.end() && i->first.group == g && i->first.kind == kind &&
         i->first.name == name) {
    used_ -= i->second;
    i = held_.erase(i);
  }
}

bool ClientMemory::image_key(GLenum target, GLint level, Key* key) {
  GLuint g = group();
  GLenum binding = texture_binding(target);
  if (!g || !binding || level < 0 || level > 31) return false;  // nothing to count, or GL's error
  long name = bound(binding);
  if (name < 0) return false;
  std::uint32_t face =
      target >= kCubeMapPositiveX && target <= kCubeMapNegativeZ ? target - kCubeMapPositiveX : 0;
  *key = Key{g, Kind::kTexture, static_cast<GLuint>(name),
             static_cast<std::uint32_t>(level) * 8 + face};
  return true;
}

bool ClientMemory::tex_image(GLenum target, GLint level, GLenum internalformat, GLsizei w,
                             GLsizei h, GLsizei d, GLsizei samples, const char* call) {
  Key key{};
  if (!image_key(target, level, &key)) return true;
  std::uint64_t bytes =
      mul(mul(mul(extent(w), extent(h)), mul(extent(d), texel_bytes(internalformat))),
          std::max<std::uint64_t>(extent(samples), 1));
  if (over_cap(key, bytes, false) && beyond_limits(target, w, h, d)) return true;
  return charge(key, bytes, false, call);
}

bool ClientMemory::compressed_image(GLenum target, GLint level, GLsizei bytes, const char* call) {
  Key key{};
  if (!image_key(target, level, &key)) return true;
  return charge(key, extent(bytes), false, call);
}

bool ClientMemory::tex_storage(GLenum target, GLuint texture, GLsizei levels, GLenum internalformat,
                               GLsizei w, GLsizei h, GLsizei d, GLsizei samples, const char* call) {
  GLuint g = group();
  if (!g) return true;
  long name = texture;
  if (target == 0) {
    // A DSA call names the texture; its target says how its extents go down the levels.
    GLint t = 0;
    keep_program_error();
    head_.glGetTextureParameteriv(texture, kTextureTarget, &t);
    if (head_.glGetError()) return true;  // no such texture: GL refuses the call
    target = static_cast<GLenum>(t);
  } else {
    GLenum binding = texture_binding(target);
    if (!binding || target == kCubeMapPositiveX) return true;
    name = bound(binding);
    if (name < 0) return true;
  }
  const std::uint64_t faces = target == kTextureCubeMap ? 6 : 1;
  std::uint64_t total = 0;
  std::uint64_t lw = extent(w), lh = extent(h), ld = extent(d);
  for (GLsizei l = 0; l < std::min<GLsizei>(levels, 32); ++l) {
    total = add(total, mul(mul(mul(lw, lh), mul(ld, faces)), texel_bytes(internalformat)));
    lw = std::max<std::uint64_t>(lw / 2, 1);
    if (target != 0x8C18) lh = std::max<std::uint64_t>(lh / 2, 1);  // 1D_ARRAY: h is layers
    if (!layered(target)) ld = std::max<std::uint64_t>(ld / 2, 1);
  }
  total = mul(total, std::max<std::uint64_t>(extent(samples), 1));
  Key key{g, Kind::kTexture, static_cast<GLuint>(name), kWholeStorage};
  if (over_cap(key, total, true) && beyond_limits(target, w, h, d)) return true;
  return charge(key, total, true, call);
}

bool ClientMemory::generate_mipmap(GLenum target, GLuint texture) {
  GLuint g = group();
  if (!g) return true;
  long name = texture;
  if (target) {
    GLenum binding = texture_binding(target);
    if (!binding) return true;
    name = bound(binding);
    if (name < 0) return true;
  }
  // The levels below the base take a third of it, and replace what the program gave them.
  std::uint64_t base = object_bytes(g, Kind::kTexture, static_cast<GLuint>(name), true);
  for (std::uint32_t part = 8; part < 32 * 8; ++part)
    if (auto it = held_.find(Key{g, Kind::kTexture, static_cast<GLuint>(name), part});
        it != held_.end()) {
      used_ -= it->second;
      held_.erase(it);
    }
  return charge(Key{g, Kind::kTexture, static_cast<GLuint>(name), kMipmaps}, base / 3, false,
                "glGenerateMipmap");
}

bool ClientMemory::buffer_store(GLenum target, GLuint buffer, GLsizeiptr size, const char* call) {
  GLuint g = group();
  if (!g || size < 0) return true;  // a negative size is GL's error
  long name = buffer;
  if (target) {
    GLenum binding = buffer_binding(target);
    if (!binding) return true;
    name = bound(binding);
    if (name <= 0) return true;  // no buffer bound: GL's error
  }
  return charge(Key{g, Kind::kBuffer, static_cast<GLuint>(name), 0},
                static_cast<std::uint64_t>(size), false, call);
}

bool ClientMemory::renderbuffer_store(GLuint renderbuffer, bool use_bound, GLenum internalformat,
                                      GLsizei w, GLsizei h, GLsizei samples, const char* call) {
  GLuint g = group();
  if (!g) return true;
  long name = renderbuffer;
  if (use_bound) {
    name = bound(kRenderbufferBinding);
    if (name <= 0) return true;
  }
  std::uint64_t bytes =
      mul(mul(extent(w), extent(h)),
          mul(texel_bytes(internalformat), std::max<std::uint64_t>(extent(samples), 1)));
  Key key{g, Kind::kRenderbuffer, static_cast<GLuint>(name), 0};
  if (over_cap(key, bytes, false) && beyond_limits(kRenderbuffer, w, h, 1)) return true;
  return charge(key, bytes, false, call);
}

void ClientMemory::release(Kind kind, GLsizei n, const GLuint* names) {
  GLuint g = group();
  if (!g || n <= 0 || !names) return;
  for (GLsizei i = 0; i < n; ++i)
    if (names[i]) erase_object(g, kind, names[i]);
}

}  // namespace tessera::server
