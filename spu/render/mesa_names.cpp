// Which gl* names Mesa implements, asked without side effects.

#include <dlfcn.h>

#include "backend.h"
#include "tessera/log.h"

namespace tessera::render {

MesaNames::MesaNames() {
  // OSMesaGetProcAddress and eglGetProcAddress make up a do-nothing entry point for any gl*
  // name Mesa does not know, until glapi's table of spare slots runs out. glapi's own lookup
  // of its static entry points (aliases included) creates nothing, so a name it does not
  // know can be refused by name instead. The module links libOSMesa, so libglapi is loaded.
  if (void* h = dlopen("libglapi.so.0", RTLD_LAZY | RTLD_NOLOAD)) {
    offset_ = reinterpret_cast<int (*)(const char*)>(dlsym(h, "_glapi_get_proc_offset"));
    dlclose(h);  // NOLOAD only added a reference
  }
  if (!offset_)
    log_warn(
        "render: Mesa's glapi (_glapi_get_proc_offset) not found; every gl* name counts as "
        "provided, and the ones Mesa lacks do nothing when called");
}

bool MesaNames::knows(const char* name) const {
  return !offset_ || offset_(name) >= 0;
}

}  // namespace tessera::render
