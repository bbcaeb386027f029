#include "server_chain.h"

namespace tessera::server {

std::unique_ptr<Chain> load_chain(const ChainConfig& config, ServerHost& host, std::string* error) {
  return Chain::load(config.entries, config.spu_dir, host, error);
}

std::unique_ptr<ServerCore> ServerCore::start(const ChainConfig& config, SchedulerOptions options,
                                              std::string* error) {
  std::unique_ptr<ServerCore> core(new ServerCore());
  core->chain_ = load_chain(config, core->host_, error);
  if (!core->chain_) return nullptr;
  Chain& c = *core->chain_;
  core->scheduler_ = std::make_unique<Scheduler>(c.head(), c.spu(c.size() - 1).table, options);
  core->host_.set_scheduler(core->scheduler_.get());
  return core;
}

void ServerCore::shutdown() {
  if (shut_down_) return;
  shut_down_ = true;
  scheduler_->stop();
  chain_->shutdown();
}

bool probe_server_info(const ChainConfig& config, net::ServerInfo* info, std::string* error) {
  ServerHost host = ServerHost::probe_host();
  std::unique_ptr<Chain> chain = load_chain(config, host, error);
  if (!chain) return false;
  const DispatchTable& t = chain->head();
  // Ids far from what clients use; this chain is private to the probe anyway.
  constexpr GLuint kWin = 0xfffffff0u, kCtx = 0xfffffff0u;
  t.crCreateContext(kCtx, 0, 1 | 2 | 4 | 8, 0, 0, 0);
  t.crWindowCreate(kWin, 1 | 2 | 4 | 8, 16, 16);
  t.crMakeCurrent(kWin, kWin, kCtx);
  auto str = [&](GLenum name) {
    const GLubyte* s = t.glGetString(name);
    return s ? std::string(reinterpret_cast<const char*>(s)) : std::string();
  };
  info->vendor = str(0x1F00);
  info->renderer = str(0x1F01);
  info->version = str(0x1F02);
  info->shading_language_version = str(0x8B8C);
  info->extensions = str(0x1F03);
  for (GLenum pname : {0x0D33u /* MAX_TEXTURE_SIZE */, 0x0D32u /* MAX_LIST_NESTING */,
                       0x0D3Au /* MAX_VIEWPORT_DIMS */, 0x8073u /* MAX_3D_TEXTURE_SIZE */}) {
    GLint v[2] = {0, 0};
    t.glGetIntegerv(pname, v);
    info->limits.emplace_back(pname, v[0]);
  }
  // A core profile's answers differ (no GL_ARB_compatibility, the version string says
  // "Core Profile"), when the backend makes core contexts at all: a program that asked for
  // one must see them, or it takes its context for a compatibility one.
  constexpr GLuint kCoreCtx = kCtx - 1;
  t.crCreateContext(kCoreCtx, 0, 1 | 2 | 4 | 8, 3, 2, 1 /* core */);
  t.crMakeCurrent(kWin, kWin, kCoreCtx);
  std::string core_version = str(0x1F02);
  if (!core_version.empty() && core_version != info->version) {
    info->core_version = core_version;
    info->core_shading_language_version = str(0x8B8C);
    GLint count = 0;
    t.glGetIntegerv(0x821D /* NUM_EXTENSIONS */, &count);
    for (GLint i = 0; i < count; ++i) {
      const GLubyte* e = t.glGetStringi(0x1F03, static_cast<GLuint>(i));
      if (!e) continue;
      if (!info->core_extensions.empty()) info->core_extensions += ' ';
      info->core_extensions += reinterpret_cast<const char*>(e);
    }
  }
  // An OpenGL ES 2.0 context (GLX_CONTEXT_ES2_PROFILE_BIT_EXT), which Mesa gives at the
  // highest ES version it has; a backend without ES contexts answers no "OpenGL ES" version.
  constexpr GLuint kEsCtx = kCtx - 2;
  // Bit 30 marks the probe's request (overlay.toml): a backend that makes no ES contexts
  // refuses it without an error message, and the core context stays current.
  t.crCreateContext(kEsCtx, 0, 1 | 2 | 4 | 8, 2, 0, 4 /* ES2 */ | (1 << 30));
  t.crMakeCurrent(kWin, kWin, kEsCtx);
  std::string es_version = str(0x1F02);
  if (es_version.rfind("OpenGL ES ", 0) == 0) {
    info->es_version = es_version;
    info->es_shading_language_version = str(0x8B8C);
    info->es_extensions = str(0x1F03);
  }
  t.crMakeCurrent(0, 0, 0);
  t.crWindowDestroy(kWin);
  t.crDestroyContext(kEsCtx);
  t.crDestroyContext(kCoreCtx);
  t.crDestroyContext(kCtx);
  chain->shutdown();
  if (info->renderer.empty()) {
    *error = "the server's SPU chain answered no GL_RENDERER (does it end in render?)";
    return false;
  }
  return true;
}

}  // namespace tessera::server
