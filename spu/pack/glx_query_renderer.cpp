// GLX_MESA_query_renderer, answered from the servers' handshake: the renderer a program
// learns of is the servers' (the one that draws its pictures), never the client machine's.
// One renderer per screen; what the handshake does not say (PCI ids, video memory) is
// answered as Mesa answers for a software renderer, or 0.

#include <cstdio>
#include <cstring>
#include <string>

#include "glx_frontend.h"

namespace tessera::pack {
namespace {
constexpr int kVENDOR_ID = 0x8183, kDEVICE_ID = 0x8184, kVERSION = 0x8185, kACCELERATED = 0x8186,
              kVIDEO_MEMORY = 0x8187, kUNIFIED_MEMORY = 0x8188, kPREFERRED_PROFILE = 0x8189,
              kCORE_VERSION = 0x818A, kCOMPAT_VERSION = 0x818B, kES_VERSION = 0x818C,
              kES2_VERSION = 0x818D;
constexpr unsigned kCOMPATIBILITY_PROFILE_BIT = 0x2;
constexpr unsigned kUnknownPciId = 0xFFFFFFFFu;  // what Mesa gives for a renderer with none

// The first "N.M" in a version string (GL's "4.5 (Compatibility Profile) Mesa 22.3.6",
// ES's "OpenGL ES 3.2 Mesa 22.3.6"); 0.0 for none.
void gl_version(const std::string& s, unsigned v[2]) {
  v[0] = v[1] = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s[i] >= '0' && s[i] <= '9' && (i == 0 || s[i - 1] == ' ') &&
        std::sscanf(s.c_str() + i, "%u.%u", &v[0], &v[1]) == 2)
      return;
  v[0] = v[1] = 0;
}

bool software(const net::ServerInfo& info) {
  for (const char* name : {"llvmpipe", "softpipe", "swrast", "Software"})
    if (info.renderer.find(name) != std::string::npos) return true;
  return false;
}
}  // namespace

bool GlxFrontend::renderer_integer(int attribute, unsigned* value) {
  const net::ServerInfo& info = server_info();
  unsigned v[3] = {0, 0, 0};
  int n = 1;
  switch (attribute) {
    case kVENDOR_ID:
    case kDEVICE_ID:
      v[0] = kUnknownPciId;
      break;
    case kVERSION: {
      // The driver's version: Mesa's, from its version string, else 0.0.0.
      n = 3;
      const std::size_t at = info.version.find("Mesa ");
      if (at != std::string::npos &&
          std::sscanf(info.version.c_str() + at + 5, "%u.%u.%u", &v[0], &v[1], &v[2]) < 1)
        v[0] = v[1] = v[2] = 0;
      break;
    }
    case kACCELERATED:
      v[0] = software(info) ? 0 : 1;
      break;
    case kVIDEO_MEMORY:
      v[0] = 0;  // the servers' memory is not in the handshake
      break;
    case kUNIFIED_MEMORY:
      v[0] = software(info) ? 1 : 0;
      break;
    case kPREFERRED_PROFILE:
      // glXCreateContext's contexts here are compatibility ones.
      v[0] = kCOMPATIBILITY_PROFILE_BIT;
      break;
    case kCORE_VERSION:
      n = 2;
      gl_version(info.core_version.empty() ? info.version : info.core_version, v);
      if (v[0] < 3 || (v[0] == 3 && v[1] < 2)) v[0] = v[1] = 0;  // no core profile
      break;
    case kCOMPAT_VERSION:
      n = 2;
      gl_version(info.version, v);
      break;
    case kES_VERSION:  // OpenGL ES 1.x: the servers make none
      n = 2;
      break;
    case kES2_VERSION:
      n = 2;
      if (!info.es_version.empty()) gl_version(info.es_version, v);
      break;
    default:
      return false;
  }
  std::memcpy(value, v, sizeof(unsigned) * std::size_t(n));
  return true;
}

const char* GlxFrontend::renderer_string(int attribute) {
  const net::ServerInfo& info = server_info();
  if (attribute == kVENDOR_ID) return info.vendor.c_str();
  if (attribute == kDEVICE_ID) return info.renderer.c_str();
  return nullptr;
}

void GlxFrontend::install_query_renderer(DispatchTable& t) {
  // Renderer 0 of any screen is the servers'; there is no other.
  t.glXQueryRendererIntegerMESA = {
      [](void* s, Display*, int, int renderer, int attribute, unsigned* value) -> Bool {
        return renderer == 0 && value &&
               static_cast<GlxFrontend*>(s)->renderer_integer(attribute, value);
      },
      this};
  t.glXQueryCurrentRendererIntegerMESA = {[](void* s, int attribute, unsigned* value) -> Bool {
                                            auto* f = static_cast<GlxFrontend*>(s);
                                            return f->cur_ctx_ && value &&
                                                   f->renderer_integer(attribute, value);
                                          },
                                          this};
  t.glXQueryRendererStringMESA = {
      [](void* s, Display*, int, int renderer, int attribute) -> const char* {
        return renderer == 0 ? static_cast<GlxFrontend*>(s)->renderer_string(attribute) : nullptr;
      },
      this};
  t.glXQueryCurrentRendererStringMESA = {[](void* s, int attribute) -> const char* {
                                           auto* f = static_cast<GlxFrontend*>(s);
                                           return f->cur_ctx_ ? f->renderer_string(attribute)
                                                              : nullptr;
                                         },
                                         this};
}

}  // namespace tessera::pack
