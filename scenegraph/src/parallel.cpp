#include "tessera/scenegraph/parallel.h"

#include <GL/glx.h>
#include <dlfcn.h>

#include <cerrno>
#include <cstdlib>
#include <stdexcept>

namespace tessera::scenegraph {

namespace {

template <typename T>
T proc(const char* name) {
  return reinterpret_cast<T>(glXGetProcAddressARB(reinterpret_cast<const GLubyte*>(name)));
}

bool answers_null_for_unknown_names() {
  // Under Tessera's faker the probe is skipped: the faker reports every unknown name it is
  // asked for, and a probe would put a false error into every run's log.
  if (dlsym(RTLD_DEFAULT, "tessera_faker_marker")) return true;
  return proc<void (*)()>("glTesseraSceneGraphNoSuchFunction") == nullptr;
}

int parse_int(const char* text, const char* what) {
  std::string t = text;
  char* end = nullptr;
  errno = 0;
  long v = std::strtol(t.c_str(), &end, 10);
  if (t.empty() || *end != '\0' || errno == ERANGE || v < -1000000 || v > 1000000)
    throw std::runtime_error(std::string(what) + "='" + t + "' is not a number");
  return static_cast<int>(v);
}

}  // namespace

CrFunctions load_cr_functions() {
  CrFunctions f;
  if (!answers_null_for_unknown_names()) return f;
  f.barrier_create = proc<PFNGLBARRIERCREATECRPROC>("glBarrierCreateCR");
  f.barrier_destroy = proc<PFNGLBARRIERDESTROYCRPROC>("glBarrierDestroyCR");
  f.barrier_exec = proc<PFNGLBARRIEREXECCRPROC>("glBarrierExecCR");
  f.semaphore_create = proc<PFNGLSEMAPHORECREATECRPROC>("glSemaphoreCreateCR");
  f.semaphore_destroy = proc<PFNGLSEMAPHOREDESTROYCRPROC>("glSemaphoreDestroyCR");
  f.semaphore_p = proc<PFNGLSEMAPHOREPCRPROC>("glSemaphorePCR");
  f.semaphore_v = proc<PFNGLSEMAPHOREVCRPROC>("glSemaphoreVCR");
  f.chromium_parameterv = proc<PFNGLCHROMIUMPARAMETERVCRPROC>("glChromiumParametervCR");
  return f;
}

RankSize rank_size_from(const char* env_rank, const char* env_size, std::optional<int> rank,
                        std::optional<int> size) {
  RankSize rs;
  if (size) {
    rs.size = *size;
    if (rs.size < 1)
      throw std::runtime_error("--ranks " + std::to_string(rs.size) + ": wants 1 or more");
  } else if (env_size && *env_size) {
    rs.size = parse_int(env_size, "CR_SIZE");
    if (rs.size < 1)
      throw std::runtime_error("CR_SIZE=" + std::to_string(rs.size) + ": wants 1 or more");
  }
  std::string rank_from = "CR_RANK";
  if (rank) {
    rs.rank = *rank;
    rank_from = "--rank";
  } else if (env_rank && *env_rank) {
    rs.rank = parse_int(env_rank, "CR_RANK");
  }
  if (rs.rank < 0 || rs.rank >= rs.size)
    throw std::runtime_error(rank_from + " " + std::to_string(rs.rank) + " is not a rank of " +
                             std::to_string(rs.size) + " (wants 0 to " +
                             std::to_string(rs.size - 1) + ")");
  return rs;
}

RankSize rank_size_from_environment(std::optional<int> rank, std::optional<int> size) {
  return rank_size_from(std::getenv("CR_RANK"), std::getenv("CR_SIZE"), rank, size);
}

Parallel::Parallel(RankSize rs, CrFunctions fns) : rank_(rs.rank), size_(rs.size), fns_(fns) {
  if (size_ > 1 && !fns_.has_synchronization())
    throw std::runtime_error(
        std::to_string(size_) +
        " ranks, but this libGL has no GL_CR_synchronization (glBarrierCreateCR, ...): the "
        "ranks' streams cannot be ordered. Run the ranks through Tessera's faker (crlaunch "
        "with processes = N), or run one rank");
}

void Parallel::barrier_create(GLuint name) const {
  if (synchronizing()) fns_.barrier_create(name, static_cast<GLuint>(size_));
}
void Parallel::barrier_exec(GLuint name) const {
  if (synchronizing()) fns_.barrier_exec(name);
}
void Parallel::barrier_destroy(GLuint name) const {
  if (synchronizing()) fns_.barrier_destroy(name);
}
void Parallel::semaphore_create(GLuint name, GLuint value) const {
  if (synchronizing()) fns_.semaphore_create(name, value);
}
void Parallel::semaphore_p(GLuint name) const {
  if (synchronizing()) fns_.semaphore_p(name);
}
void Parallel::semaphore_v(GLuint name) const {
  if (synchronizing()) fns_.semaphore_v(name);
}
void Parallel::semaphore_destroy(GLuint name) const {
  if (synchronizing()) fns_.semaphore_destroy(name);
}

void Parallel::object_bbox(const double box[6]) const {
  if (!fns_.chromium_parameterv) return;
  GLfloat b[6];
  for (int i = 0; i < 6; ++i) b[i] = static_cast<GLfloat>(box[i]);
  fns_.chromium_parameterv(GL_OBJECT_BBOX_CR, GL_FLOAT, 6, b);
}

void Parallel::object_bbox_reset() const {
  if (fns_.chromium_parameterv) fns_.chromium_parameterv(GL_DEFAULT_BBOX_CR, GL_FLOAT, 0, nullptr);
}

}  // namespace tessera::scenegraph
