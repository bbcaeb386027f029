// passthrough: every command goes to the system libGL/GLX, unchanged.

#include "tessera/dispatch/real_gl.h"
#include "tessera/spu/spu.h"

namespace tessera {
namespace {

class PassthroughSpu : public Spu {
 public:
  PassthroughSpu(std::unique_ptr<RealGL> gl, SpuHost& host)
      : gl_(std::move(gl)), missing_("is not provided by the system libGL '" + gl_->path() + "'") {
    missing_.fill(table);
    forward_.guard = &host;
    for (std::size_t i = 0; i < kCommandCount; ++i)
      forward_.procs[i] = gl_->proc(kCommands[i].name);
    forward_.fill(table);
  }

 private:
  std::unique_ptr<RealGL> gl_;
  Refuser missing_;
  Forwarder forward_;
};

std::unique_ptr<Spu> create(const SpuArgs& args, std::string* error) {
  std::unique_ptr<RealGL> gl = RealGL::open(error);
  if (!gl) return nullptr;
  return std::make_unique<PassthroughSpu>(std::move(gl), args.host);
}

const SpuDescriptor kDescriptor{kSpuAbi,
                                kDispatchAbi,
                                "passthrough",
                                "calls the system libGL and GLX (CR_SYSTEM_GL_PATH)",
                                true,
                                nullptr,
                                0,
                                &create};

}  // namespace
}  // namespace tessera

TESSERA_SPU_EXPORT(tessera::kDescriptor)
