// The parallel context of one rank: its rank and the number of ranks, and Chromium's
// GL_CR_synchronization barriers and semaphores (sdk/include/GL/tessera_cr.h) that order
// the ranks' GL streams on the servers.
//
// Barriers and semaphores run in the servers: they never block this process, they only
// order the streams. Nothing program-side may rely on them.
#pragma once

#include <GL/gl.h>
#include <GL/tessera_cr.h>

#include <optional>
#include <string>

namespace tessera::scenegraph {

// The GL_CR_* functions, or null where there are none.
struct CrFunctions {
  PFNGLBARRIERCREATECRPROC barrier_create = nullptr;
  PFNGLBARRIERDESTROYCRPROC barrier_destroy = nullptr;
  PFNGLBARRIEREXECCRPROC barrier_exec = nullptr;
  PFNGLSEMAPHORECREATECRPROC semaphore_create = nullptr;
  PFNGLSEMAPHOREDESTROYCRPROC semaphore_destroy = nullptr;
  PFNGLSEMAPHOREPCRPROC semaphore_p = nullptr;
  PFNGLSEMAPHOREVCRPROC semaphore_v = nullptr;
  PFNGLCHROMIUMPARAMETERVCRPROC chromium_parameterv = nullptr;

  bool has_synchronization() const {
    return barrier_create && barrier_destroy && barrier_exec && semaphore_create &&
           semaphore_destroy && semaphore_p && semaphore_v;
  }
};

// Fetches the GL_CR_* functions with glXGetProcAddressARB. glvnd's libGL hands out a
// dispatch stub for any name that starts with "gl", known or not, so a non-null address
// from it means nothing: the functions are taken only when the process runs on a libGL
// that answers NULL for names it does not know (Tessera's faker, which is detected by its
// marker symbol, or another library that passes the same probe).
CrFunctions load_cr_functions();

// Rank and size from CR_RANK / CR_SIZE (crlaunch sets them for `processes = N`), each
// overridden by the given value when there is one. Both absent: rank 0 of 1. Throws
// std::runtime_error naming the bad value (not a number, size < 1, rank outside [0, size)).
struct RankSize {
  int rank = 0;
  int size = 1;
};
RankSize rank_size_from(const char* env_rank, const char* env_size, std::optional<int> rank,
                        std::optional<int> size);
RankSize rank_size_from_environment(std::optional<int> rank, std::optional<int> size);

class Parallel {
 public:
  // Throws std::runtime_error when size > 1 but the synchronization functions are missing
  // (the ranks' streams could not be ordered).
  Parallel(RankSize rs, CrFunctions fns);

  int rank() const { return rank_; }
  int size() const { return size_; }
  // Whether barriers reach a server. With one rank there is nothing to order, so barriers
  // are not sent at all; without the functions they cannot be.
  bool synchronizing() const { return size_ > 1; }
  const CrFunctions& functions() const { return fns_; }

  // Barriers count every rank: each rank must execute each barrier it creates.
  void barrier_create(GLuint name) const;
  void barrier_exec(GLuint name) const;
  void barrier_destroy(GLuint name) const;
  void semaphore_create(GLuint name, GLuint value) const;
  void semaphore_p(GLuint name) const;
  void semaphore_v(GLuint name) const;
  void semaphore_destroy(GLuint name) const;

  // GL_OBJECT_BBOX_CR for tilesort: the draws that follow lie inside `box` (object
  // coordinates); object_bbox_reset goes back to bounds from the vertices. No-ops when the
  // function is absent.
  bool has_bbox() const { return fns_.chromium_parameterv != nullptr; }
  void object_bbox(const double box[6]) const;
  void object_bbox_reset() const;

 private:
  int rank_;
  int size_;
  CrFunctions fns_;
};

}  // namespace tessera::scenegraph
