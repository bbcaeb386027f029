#pragma once

#include <cstdio>
#include <mutex>
#include <string>
#include <vector>

#include "tessera/spu/spu.h"

namespace tessera::print {

// One log line being built: "glName(arg, arg) = result".
class Line {
 public:
  explicit Line(const char* name);
  ~Line();
  void enumeration(unsigned int v, const char* group);
  void boolean(unsigned char v);
  void bitfield(unsigned int v, const char* group);
  void internal_format(int v);
  void integer(long long v);
  void uinteger(unsigned long long v);
  void hex(unsigned long long v);
  void real(double v);
  void ptr(const void* p);
  void str(const char* s);
  void result();
  const std::string& finish();

 private:
  void next_arg();
  std::string text_;
  bool first_ = true;
  bool closed_ = false;
};

class PrintSpu : public Spu {
 public:
  PrintSpu(const SpuArgs& args, std::FILE* out, bool owns, std::vector<std::string> filter);
  ~PrintSpu() override;
  const DispatchTable& next() const { return next_; }
  bool wants(std::size_t slot) const;
  void emit(Line& line);
  void shutdown() override;

 private:
  DispatchTable next_;
  std::FILE* out_;
  bool owns_;
  std::vector<std::string> filter_;
  std::mutex mu_;
};

void install_print_functions(DispatchTable& table, PrintSpu* spu);

}  // namespace tessera::print
