#include "tessera/dispatch/real_gl.h"

#include <dlfcn.h>

#include <cstdlib>
#include <cstring>

#include "tessera/log.h"

namespace tessera {
namespace {

// The faker exports this marker so any library can tell whether an address is Tessera's.
constexpr const char* kFakerMarker = "tessera_faker_marker";

const void* base_of(const void* addr) {
  Dl_info info;
  if (!addr || !dladdr(addr, &info)) return nullptr;
  return info.dli_fbase;
}

}  // namespace

std::string RealGL::default_path() {
  const char* env = std::getenv("CR_SYSTEM_GL_PATH");
  if (env && *env) return env;
  return TESSERA_SYSTEM_GL;
}

std::unique_ptr<RealGL> RealGL::open(std::string* error) {
  std::string path = default_path();
  if (path.find('/') == std::string::npos) {
    *error = "CR_SYSTEM_GL_PATH='" + path +
             "' must be a full path: a bare name could find Tessera's own libGL.so.1";
    return nullptr;
  }
  void* h = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!h) {
    *error = "cannot open the system libGL '" + path + "': " + dlerror();
    return nullptr;
  }
  if (void* marker = dlsym(h, kFakerMarker)) {
    // dlsym on a handle also searches that library's dependencies, so only refuse when the
    // marker lives in the library itself.
    Dl_info info;
    if (dladdr(marker, &info) && info.dli_fname && std::strstr(info.dli_fname, path.c_str())) {
      *error = "the system libGL '" + path +
               "' is Tessera's own faker; set CR_SYSTEM_GL_PATH to the real libGL.so.1";
      dlclose(h);
      return nullptr;
    }
  }
  auto gl = std::unique_ptr<RealGL>(new RealGL(h, path));
  gl->get_proc_address_ =
      reinterpret_cast<void* (*)(const unsigned char*)>(gl->proc("glXGetProcAddressARB"));
  return gl;
}

RealGL::RealGL(void* handle, std::string path) : handle_(handle), path_(std::move(path)) {
  faker_base_ = base_of(dlsym(RTLD_DEFAULT, kFakerMarker));
}

// The library stays mapped: other threads may still be running through its functions while
// the process exits.
RealGL::~RealGL() = default;

void* RealGL::proc(const char* name) {
  void* p = dlsym(handle_, name);
  if (!p && get_proc_address_ && std::strncmp(name, "gl", 2) == 0) {
    p = get_proc_address_(reinterpret_cast<const unsigned char*>(name));
  }
  if (p && faker_base_ && base_of(p) == faker_base_) {
    log_error(std::string("the real ") + name + " from '" + path_ +
              "' is Tessera's own function; refusing to bind it (it would call itself)");
    return nullptr;
  }
  return p;
}

}  // namespace tessera
