#include "immediate_flush.h"

namespace tessera::render {
namespace {

// Whether a glBegin/glEnd primitive may still be queued in the context current on this
// thread (GL's current context is per thread too).
thread_local bool tls_immediate_queued = false;

}  // namespace

template <auto Member, class R, class... A>
struct ImmediateFlush::BufferWrite<Member, Slot<R, A...>> {
  static R call(void* self, A... a) {
    auto* f = static_cast<ImmediateFlush*>(self);
    if (tls_immediate_queued) {
      tls_immediate_queued = false;
      f->next_.glFlush();
    }
    return (f->next_.*Member)(a...);
  }
};

template <auto Member, class R, class... A>
struct ImmediateFlush::MayDrawImmediate<Member, Slot<R, A...>> {
  static R call(void* self, A... a) {
    tls_immediate_queued = true;
    return (static_cast<ImmediateFlush*>(self)->next_.*Member)(a...);
  }
};

void ImmediateFlush::install(DispatchTable& t) {
  next_ = t;
#define TESSERA_WRAP(kind, name) \
  t.name = {&kind<&DispatchTable::name, decltype(t.name)>::call, this};
  TESSERA_WRAP(MayDrawImmediate, glEnd)
  TESSERA_WRAP(MayDrawImmediate, glCallList)
  TESSERA_WRAP(MayDrawImmediate, glCallLists)
  TESSERA_WRAP(BufferWrite, glBufferData)
  TESSERA_WRAP(BufferWrite, glBufferDataARB)
  TESSERA_WRAP(BufferWrite, glBufferSubData)
  TESSERA_WRAP(BufferWrite, glBufferSubDataARB)
  TESSERA_WRAP(BufferWrite, glNamedBufferData)
  TESSERA_WRAP(BufferWrite, glNamedBufferDataEXT)
  TESSERA_WRAP(BufferWrite, glNamedBufferSubData)
  TESSERA_WRAP(BufferWrite, glNamedBufferSubDataEXT)
  TESSERA_WRAP(BufferWrite, glMapBuffer)
  TESSERA_WRAP(BufferWrite, glMapBufferARB)
  TESSERA_WRAP(BufferWrite, glMapBufferRange)
  TESSERA_WRAP(BufferWrite, glMapNamedBuffer)
  TESSERA_WRAP(BufferWrite, glMapNamedBufferEXT)
  TESSERA_WRAP(BufferWrite, glMapNamedBufferRange)
  TESSERA_WRAP(BufferWrite, glMapNamedBufferRangeEXT)
  TESSERA_WRAP(BufferWrite, glCopyBufferSubData)
  TESSERA_WRAP(BufferWrite, glCopyNamedBufferSubData)
  TESSERA_WRAP(BufferWrite, glClearBufferData)
  TESSERA_WRAP(BufferWrite, glClearBufferSubData)
  TESSERA_WRAP(BufferWrite, glClearNamedBufferData)
  TESSERA_WRAP(BufferWrite, glClearNamedBufferSubData)
#undef TESSERA_WRAP
}

}  // namespace tessera::render
