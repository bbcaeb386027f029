// EGL configs: the double-buffered window FBConfigs of the chain's GLX, with EGL's
// attributes and eglChooseConfig's rules and order (EGL 1.5, section 3.4).

#include <algorithm>
#include <map>

#include "faker_egl.h"

using namespace tessera::faker::egl;

namespace {

int glx_attrib(const Dpy& d, int index, int attr) {
  int v = 0;
  glx().GetFBConfigAttrib(d.x, d.configs[std::size_t(index)], attr, &v);
  return v;
}

EGLint renderable(const Dpy& d) {
  // ES 1 is named so that programs that ask for nothing (EGL's default is ES 1) find
  // configs; an ES 1 context itself is refused with EGL_BAD_MATCH (eglCreateContext).
  return EGL_OPENGL_BIT | (d.es ? EGL_OPENGL_ES_BIT | EGL_OPENGL_ES2_BIT | EGL_OPENGL_ES3_BIT : 0);
}

// The value of an EGL config attribute, or false for one EGL does not define.
bool config_attrib(const Dpy& d, int i, EGLint attr, EGLint* value) {
  switch (attr) {
    case EGL_BUFFER_SIZE:
      *value = glx_attrib(d, i, GLX_BUFFER_SIZE);
      break;
    case EGL_RED_SIZE:
      *value = glx_attrib(d, i, GLX_RED_SIZE);
      break;
    case EGL_GREEN_SIZE:
      *value = glx_attrib(d, i, GLX_GREEN_SIZE);
      break;
    case EGL_BLUE_SIZE:
      *value = glx_attrib(d, i, GLX_BLUE_SIZE);
      break;
    case EGL_ALPHA_SIZE:
      *value = glx_attrib(d, i, GLX_ALPHA_SIZE);
      break;
    case EGL_DEPTH_SIZE:
      *value = glx_attrib(d, i, GLX_DEPTH_SIZE);
      break;
    case EGL_STENCIL_SIZE:
      *value = glx_attrib(d, i, GLX_STENCIL_SIZE);
      break;
    case EGL_SAMPLES:
      *value = glx_attrib(d, i, GLX_SAMPLES);
      break;
    case EGL_SAMPLE_BUFFERS:
      *value = glx_attrib(d, i, GLX_SAMPLE_BUFFERS);
      break;
    case EGL_NATIVE_VISUAL_ID:
      *value = glx_attrib(d, i, GLX_VISUAL_ID);
      break;
    case EGL_CONFIG_ID:
      *value = i + 1;
      break;
    case EGL_NATIVE_VISUAL_TYPE:
      *value = TrueColor;
      break;
    case EGL_SURFACE_TYPE:
      *value = EGL_WINDOW_BIT | EGL_PBUFFER_BIT | EGL_PIXMAP_BIT;
      break;
    case EGL_MAX_PBUFFER_WIDTH:
    case EGL_MAX_PBUFFER_HEIGHT:
      *value = kMaxPbufferSide;
      break;
    case EGL_MAX_PBUFFER_PIXELS:
      *value = kMaxPbufferSide * kMaxPbufferSide;
      break;
    case EGL_RENDERABLE_TYPE:
    case EGL_CONFORMANT:
      *value = renderable(d);
      break;
    case EGL_COLOR_BUFFER_TYPE:
      *value = EGL_RGB_BUFFER;
      break;
    case EGL_CONFIG_CAVEAT:
    case EGL_TRANSPARENT_TYPE:
      *value = EGL_NONE;
      break;
    case EGL_MAX_SWAP_INTERVAL:
      *value = 1;
      break;
    case EGL_NATIVE_RENDERABLE:
    case EGL_BIND_TO_TEXTURE_RGB:
    case EGL_BIND_TO_TEXTURE_RGBA:
      *value = EGL_FALSE;
      break;
    case EGL_LEVEL:
    case EGL_LUMINANCE_SIZE:
    case EGL_ALPHA_MASK_SIZE:
    case EGL_MIN_SWAP_INTERVAL:
    case EGL_TRANSPARENT_RED_VALUE:
    case EGL_TRANSPARENT_GREEN_VALUE:
    case EGL_TRANSPARENT_BLUE_VALUE:
      *value = 0;
      break;
    default:
      return false;
  }
  return true;
}

enum class Match { kAtLeast, kExact, kMask };

// eglChooseConfig's rule and default for each attribute (EGL 1.5, table 3.4).
bool choose_rule(EGLint attr, Match* rule, EGLint* dflt) {
  *rule = Match::kAtLeast;
  *dflt = 0;
  switch (attr) {
    case EGL_BUFFER_SIZE:
    case EGL_RED_SIZE:
    case EGL_GREEN_SIZE:
    case EGL_BLUE_SIZE:
    case EGL_ALPHA_SIZE:
    case EGL_DEPTH_SIZE:
    case EGL_STENCIL_SIZE:
    case EGL_SAMPLES:
    case EGL_SAMPLE_BUFFERS:
    case EGL_LUMINANCE_SIZE:
    case EGL_ALPHA_MASK_SIZE:
      return true;
    case EGL_SURFACE_TYPE:
      *rule = Match::kMask;
      *dflt = EGL_WINDOW_BIT;
      return true;
    case EGL_RENDERABLE_TYPE:
      *rule = Match::kMask;
      *dflt = EGL_OPENGL_ES_BIT;
      return true;
    case EGL_CONFORMANT:
      *rule = Match::kMask;
      return true;
    case EGL_COLOR_BUFFER_TYPE:
      *rule = Match::kExact;
      *dflt = EGL_RGB_BUFFER;
      return true;
    case EGL_LEVEL:
      *rule = Match::kExact;
      return true;
    case EGL_TRANSPARENT_TYPE:
      *rule = Match::kExact;
      *dflt = EGL_NONE;
      return true;
    case EGL_CONFIG_ID:
    case EGL_CONFIG_CAVEAT:
    case EGL_NATIVE_RENDERABLE:
    case EGL_NATIVE_VISUAL_TYPE:
    case EGL_MAX_SWAP_INTERVAL:
    case EGL_MIN_SWAP_INTERVAL:
    case EGL_BIND_TO_TEXTURE_RGB:
    case EGL_BIND_TO_TEXTURE_RGBA:
    case EGL_TRANSPARENT_RED_VALUE:
    case EGL_TRANSPARENT_GREEN_VALUE:
    case EGL_TRANSPARENT_BLUE_VALUE:
      *rule = Match::kExact;
      *dflt = EGL_DONT_CARE;
      return true;
    case EGL_MAX_PBUFFER_WIDTH:
    case EGL_MAX_PBUFFER_HEIGHT:
    case EGL_MAX_PBUFFER_PIXELS:
    case EGL_NATIVE_VISUAL_ID:
      *rule = Match::kExact;
      *dflt = EGL_DONT_CARE;
      return true;  // ignored by the spec's rule; kept exact unless left at EGL_DONT_CARE
  }
  return false;
}

}  // namespace

TESSERA_EGL_EXPORT EGLBoolean eglGetConfigs(EGLDisplay dpy, EGLConfig* configs, EGLint size,
                                            EGLint* num) {
  Dpy* d = display(dpy);
  if (!d) return EGL_FALSE;
  if (!num) return fail(EGL_BAD_PARAMETER);
  EGLint n = EGLint(d->configs.size());
  if (configs) n = std::min(n, std::max<EGLint>(size, 0));
  for (EGLint i = 0; configs && i < n; ++i) configs[i] = config_handle(i);
  *num = n;
  return ok();
}

TESSERA_EGL_EXPORT EGLBoolean eglGetConfigAttrib(EGLDisplay dpy, EGLConfig config, EGLint attr,
                                                 EGLint* value) {
  Dpy* d = display(dpy);
  if (!d) return EGL_FALSE;
  int i = config_index(*d, config);
  if (i < 0) return fail(EGL_BAD_CONFIG);
  EGLint v = 0;
  if (!config_attrib(*d, i, attr, &v)) return fail(EGL_BAD_ATTRIBUTE);
  if (value) *value = v;
  return ok();
}

TESSERA_EGL_EXPORT EGLBoolean eglChooseConfig(EGLDisplay dpy, const EGLint* attribs,
                                              EGLConfig* configs, EGLint size, EGLint* num) {
  Dpy* d = display(dpy);
  if (!d) return EGL_FALSE;
  if (!num) return fail(EGL_BAD_PARAMETER);
  std::map<EGLint, EGLint> want;
  for (auto [a, v] : pairs(attribs)) {
    Match rule;
    EGLint dflt;
    if (!choose_rule(a, &rule, &dflt)) return fail(EGL_BAD_ATTRIBUTE);
    want[a] = v;
  }
  std::vector<int> chosen;
  for (int i = 0; i < int(d->configs.size()); ++i) {
    bool match = true;
    // EGL_CONFIG_ID, when given, is the whole choice.
    auto id = want.find(EGL_CONFIG_ID);
    if (id != want.end() && id->second != EGL_DONT_CARE) {
      match = id->second == i + 1;
    } else {
      for (EGLint a : {EGL_BUFFER_SIZE,         EGL_RED_SIZE,
                       EGL_GREEN_SIZE,          EGL_BLUE_SIZE,
                       EGL_ALPHA_SIZE,          EGL_DEPTH_SIZE,
                       EGL_STENCIL_SIZE,        EGL_SAMPLES,
                       EGL_SAMPLE_BUFFERS,      EGL_LUMINANCE_SIZE,
                       EGL_ALPHA_MASK_SIZE,     EGL_SURFACE_TYPE,
                       EGL_RENDERABLE_TYPE,     EGL_CONFORMANT,
                       EGL_COLOR_BUFFER_TYPE,   EGL_LEVEL,
                       EGL_TRANSPARENT_TYPE,    EGL_CONFIG_CAVEAT,
                       EGL_NATIVE_RENDERABLE,   EGL_NATIVE_VISUAL_TYPE,
                       EGL_MAX_SWAP_INTERVAL,   EGL_MIN_SWAP_INTERVAL,
                       EGL_BIND_TO_TEXTURE_RGB, EGL_BIND_TO_TEXTURE_RGBA,
                       EGL_NATIVE_VISUAL_ID}) {
        Match rule;
        EGLint w;
        choose_rule(a, &rule, &w);
        if (auto it = want.find(a); it != want.end()) w = it->second;
        if (w == EGL_DONT_CARE) continue;
        EGLint have = 0;
        config_attrib(*d, i, a, &have);
        if (rule == Match::kAtLeast ? have < w
            : rule == Match::kMask  ? (have & w) != w
                                    : have != w) {
          match = false;
          break;
        }
      }
    }
    if (match) chosen.push_back(i);
  }
  // EGL's order: more colour bits (of the components asked for), then smaller buffers,
  // fewer samples, less depth and stencil, then the config id.
  auto asked = [&](EGLint a) {
    auto it = want.find(a);
    return it != want.end() && it->second != 0 && it->second != EGL_DONT_CARE;
  };
  auto key = [&](int i) {
    EGLint color = 0;
    for (EGLint a : {EGL_RED_SIZE, EGL_GREEN_SIZE, EGL_BLUE_SIZE, EGL_ALPHA_SIZE}) {
      EGLint v = 0;
      if (asked(a)) config_attrib(*d, i, a, &v);
      color += v;
    }
    std::vector<EGLint> k{-color};
    for (EGLint a :
         {EGL_BUFFER_SIZE, EGL_SAMPLE_BUFFERS, EGL_SAMPLES, EGL_DEPTH_SIZE, EGL_STENCIL_SIZE}) {
      EGLint v = 0;
      config_attrib(*d, i, a, &v);
      k.push_back(v);
    }
    k.push_back(i);
    return k;
  };
  std::stable_sort(chosen.begin(), chosen.end(), [&](int a, int b) { return key(a) < key(b); });
  EGLint n = EGLint(chosen.size());
  if (configs) {
    n = std::min(n, std::max<EGLint>(size, 0));
    for (EGLint i = 0; i < n; ++i) configs[i] = config_handle(chosen[std::size_t(i)]);
  }
  *num = n;
  return ok();
}
