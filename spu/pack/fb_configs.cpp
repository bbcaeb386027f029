#include "fb_configs.h"

#include <cstdlib>
#include <vector>

namespace tessera::pack {
namespace {

// GLX tokens (glx.h).
constexpr int kUSE_GL = 1, kBUFFER_SIZE = 2, kLEVEL = 3, kRGBA = 4, kDOUBLEBUFFER = 5, kSTEREO = 6,
              kAUX_BUFFERS = 7, kRED = 8, kGREEN = 9, kBLUE = 10, kALPHA = 11, kDEPTH = 12,
              kSTENCIL = 13, kACCUM_RED = 14, kACCUM_ALPHA = 17;
constexpr int kCONFIG_CAVEAT = 0x20, kX_VISUAL_TYPE = 0x22, kTRANSPARENT_TYPE = 0x23,
              kVISUAL_ID = 0x800B, kDRAWABLE_TYPE = 0x8010, kRENDER_TYPE = 0x8011,
              kX_RENDERABLE = 0x8012, kFBCONFIG_ID = 0x8013, kSAMPLE_BUFFERS = 100000,
              kSAMPLES = 100001, kMAX_PBUFFER_WIDTH = 0x8016, kMAX_PBUFFER_HEIGHT = 0x8017,
              kMAX_PBUFFER_PIXELS = 0x8018;
constexpr int kNONE = 0x8000, kTRUE_COLOR = 0x8002, kDONT_CARE = -1;
constexpr int kWINDOW_BIT = 1, kPIXMAP_BIT = 2, kPBUFFER_BIT = 4, kRGBA_BIT = 1;

}  // namespace

FbConfigs::FbConfigs() {
  // Ordered from the smallest to the richest: what glXChooseFBConfig returns first is the
  // closest to a minimal request.
  // GLX sorts fewer samples first, so the multisample configs come after all the others.
  int i = 0;
  for (int samples : {0, kMultisampleSamples})
    for (int dbl = 0; dbl < 2; ++dbl)
      for (int stencil : {0, 8})
        for (int depth : {0, 24})
          for (int alpha : {0, 8}) {
            FbConfig& c = configs_[i];
            c.id = ++i;
            c.double_buffer = dbl;
            c.alpha = alpha;
            c.depth = depth;
            c.stencil = stencil;
            c.samples = samples;
          }
}

GLuint FbConfig::visual_bits() const {
  GLuint bits =
      (double_buffer ? 1u : 0u) | (depth ? 2u : 0u) | (stencil ? 4u : 0u) | (alpha ? 8u : 0u);
  // Accumulation buffers, which GL 1.x programs expect, exist only in single-sample windows
  // (the server draws multisample windows with EGL, whose framebuffers have none).
  if (!samples) return bits | 16u;
  return bits | 32u | static_cast<GLuint>(samples) << 8;
}

int FbConfig::attrib(int name, int visual_id) const {
  switch (name) {
    case kUSE_GL:
    case kRGBA:
    case kX_RENDERABLE:
      return 1;
    case kDOUBLEBUFFER:
      return double_buffer;
    case kBUFFER_SIZE:
      return 24 + alpha;
    case kRED:
    case kGREEN:
    case kBLUE:
      return 8;
    case kALPHA:
      return alpha;
    case kDEPTH:
      return depth;
    case kSTENCIL:
      return stencil;
    case kACCUM_RED:
    case kACCUM_RED + 1:
    case kACCUM_RED + 2:
    case kACCUM_ALPHA:
      return samples ? 0 : 16;
    case kSAMPLE_BUFFERS:
      return samples ? 1 : 0;
    case kSAMPLES:
      return samples;
    case kFBCONFIG_ID:
      return id;
    case kVISUAL_ID:
      return visual_id;
    case kDRAWABLE_TYPE:
      return kWINDOW_BIT | kPIXMAP_BIT | kPBUFFER_BIT;
    case kMAX_PBUFFER_WIDTH:
    case kMAX_PBUFFER_HEIGHT:
      return kMaxPbufferSide;
    case kMAX_PBUFFER_PIXELS:
      return kMaxPbufferSide * kMaxPbufferSide;
    case kRENDER_TYPE:
      return kRGBA_BIT;
    case kX_VISUAL_TYPE:
      return kTRUE_COLOR;
    case kCONFIG_CAVEAT:
    case kTRANSPARENT_TYPE:
      return kNONE;
  }
  return 0;  // level, stereo, aux buffers: none
}

GLXFBConfig* FbConfigs::choose(const int* attribs, int* n) const {
  std::vector<const FbConfig*> hits;
  for (const FbConfig& c : configs_) {
    bool ok = true;
    for (const int* a = attribs; ok && a && a[0]; a += 2) {
      int want = a[1];
      if (want == kDONT_CARE) continue;
      switch (a[0]) {
        case kRED:
        case kGREEN:
        case kBLUE:
        case kALPHA:
        case kDEPTH:
        case kSTENCIL:
        case kBUFFER_SIZE:
        case kACCUM_RED:
        case kACCUM_RED + 1:
        case kACCUM_RED + 2:
        case kACCUM_ALPHA:
        case kSAMPLES:
        case kSAMPLE_BUFFERS:
        case kAUX_BUFFERS:
          ok = c.attrib(a[0], 0) >= want;
          break;
        case kDOUBLEBUFFER:
        case kSTEREO:
        case kX_RENDERABLE:
        case kLEVEL:
        case kX_VISUAL_TYPE:
        case kFBCONFIG_ID:
          ok = c.attrib(a[0], 0) == want;
          break;
        case kDRAWABLE_TYPE:
        case kRENDER_TYPE:
          ok = (c.attrib(a[0], 0) & want) == want;
          break;
        case kCONFIG_CAVEAT:
          ok = want == kNONE;
          break;
        default:
          break;  // attributes we do not model constrain nothing
      }
    }
    if (ok) hits.push_back(&c);
  }
  if (n) *n = static_cast<int>(hits.size());
  if (hits.empty()) return nullptr;
  auto* list = static_cast<GLXFBConfig*>(std::malloc(hits.size() * sizeof(GLXFBConfig)));
  if (!list) return nullptr;
  for (std::size_t i = 0; i < hits.size(); ++i)
    list[i] = reinterpret_cast<GLXFBConfig>(const_cast<FbConfig*>(hits[i]));
  return list;
}

const FbConfig* FbConfigs::find(GLXFBConfig c) const {
  for (const FbConfig& f : configs_)
    if (reinterpret_cast<GLXFBConfig>(const_cast<FbConfig*>(&f)) == c) return &f;
  return nullptr;
}

const FbConfig& FbConfigs::for_visual_attribs(const int*) const {
  // glXChooseVisual programs (glxgears, GLUT) get every buffer: a program that did not ask
  // for depth or stencil cannot tell they are there, and one that forgot to ask still works.
  return richest();
}

}  // namespace tessera::pack
