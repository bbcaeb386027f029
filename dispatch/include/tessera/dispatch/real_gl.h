#pragma once

#include <memory>
#include <string>

namespace tessera {

// The system libGL, opened by full path (CR_SYSTEM_GL_PATH, else the one found at build
// time) so that the faker, which may be on LD_LIBRARY_PATH as libGL.so.1, never opens itself.
class RealGL {
 public:
  // nullptr and *error set when the library cannot be opened or is Tessera's own faker.
  static std::unique_ptr<RealGL> open(std::string* error);
  static std::string default_path();
  ~RealGL();

  // The real function, or nullptr if the library has none. Refuses (nullptr, logged once)
  // a symbol that resolves into Tessera's faker: calling it would recurse.
  void* proc(const char* name);
  const std::string& path() const { return path_; }

 private:
  RealGL(void* handle, std::string path);
  void* handle_;
  std::string path_;
  void* (*get_proc_address_)(const unsigned char*) = nullptr;
  const void* faker_base_ = nullptr;
};

}  // namespace tessera
