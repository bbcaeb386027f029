#include "scheduler.h"

#include <algorithm>

#include "tessera/log.h"

namespace tessera::server {
namespace {

std::string num(std::uint64_t v) {
  return std::to_string(v);
}

template <class C>
void erase_value(C& c, Stream* s) {
  c.erase(std::remove(c.begin(), c.end(), s), c.end());
}

}  // namespace

Scheduler::Scheduler(const DispatchTable& head, const DispatchTable& terminal,
                     SchedulerOptions options)
    : head_(head), terminal_(terminal), options_(options) {
  departed_.peer = "clients";
  if (options_.deadlock_timeout.count() > 0) watchdog_ = std::thread([this] { watchdog(); });
}

Scheduler::~Scheduler() {
  stop();
  if (watchdog_.joinable()) watchdog_.join();
}

void Scheduler::stop() {
  std::lock_guard lock(mu_);
  stopping_ = true;
  for (Stream* s : streams_) s->cv_.notify_all();
  final_cv_.notify_all();
  watchdog_cv_.notify_all();
}

void Scheduler::wake_next() {
  if (running_) return;
  if (!ready_.empty()) ready_.front()->cv_.notify_all();
  final_cv_.notify_all();
}

void Scheduler::join(Stream& s) {
  if (s.connection_) s.at_join_ = s.connection_->stats();
  std::lock_guard lock(mu_);
  streams_.push_back(&s);
}

void Scheduler::leave(Stream& s) {
  std::lock_guard lock(mu_);
  erase_value(streams_, &s);
  for (auto& [name, b] : barriers_) erase_value(b.waiting, &s);
  for (auto& [name, m] : semaphores_) erase_value(m.waiting, &s);
  erase_value(ready_, &s);
  add_stats(s, &departed_);
  // One client fewer may be all a barrier of "every connected client" waited for.
  release_count_zero_barriers();
  wake_next();
}

void Scheduler::client_gone(Stream& s) {
  std::lock_guard lock(mu_);
  s.gone_ = true;
}

bool Scheduler::take_turn(Stream& s) {
  std::unique_lock lock(mu_);
  if (stopping_) return false;
  ready_.push_back(&s);
  s.cv_.wait(lock, [&] { return stopping_ || (!running_ && ready_.front() == &s); });
  erase_value(ready_, &s);
  if (stopping_) {
    wake_next();
    return false;
  }
  running_ = &s;
  return true;
}

void Scheduler::take_final_turn(Stream& s) {
  std::unique_lock lock(mu_);
  final_cv_.wait(lock, [&] { return !running_; });
  running_ = &s;
}

void Scheduler::give_turn(Stream& s) {
  finish_drawing(s);
  std::lock_guard lock(mu_);
  if (running_ == &s) running_ = nullptr;
  wake_next();
}

void Scheduler::finish_drawing(Stream& s) {
  std::lock_guard lock(mu_);
  finish_drawing_locked(s);
}

void Scheduler::finish_drawing_locked(Stream& s) {
  // Another client's context may draw into the same window next: GL orders the commands of
  // two contexts only once the first has finished. One client alone pays nothing.
  if (streams_.size() > 1 && s.has_current_) terminal_.glFinish();
}

void Scheduler::set_current(Stream& s, bool has_current) {
  std::lock_guard lock(mu_);
  s.has_current_ = has_current;
}

bool Scheduler::park(std::unique_lock<std::mutex>& lock, Stream& s, Stream::Wait what,
                     GLuint name) {
  finish_drawing_locked(s);  // the turn goes to another stream now
  s.wait_ = what;
  s.wait_name_ = name;
  s.granted_ = false;
  s.reported_ = false;
  s.parked_at_ = std::chrono::steady_clock::now();
  running_ = nullptr;
  wake_next();
  s.cv_.wait(lock, [&] { return s.granted_ || s.cancelled_ || stopping_; });
  s.wait_ = Stream::Wait::kNone;
  int kind = what == Stream::Wait::kBarrier ? 0 : what == Stream::Wait::kSemaphore ? 1 : 2;
  s.parked_ns_[kind] +=
      static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                     std::chrono::steady_clock::now() - s.parked_at_)
                                     .count());
  if (s.cancelled_ || stopping_) {
    erase_value(ready_, &s);
    wake_next();
    return false;
  }
  // grant() queued it; the turn comes in the order streams were released.
  s.cv_.wait(lock, [&] { return stopping_ || (!running_ && ready_.front() == &s); });
  erase_value(ready_, &s);
  if (stopping_) {
    wake_next();
    return false;
  }
  running_ = &s;
  return true;
}

void Scheduler::grant(Stream& s) {
  s.granted_ = true;
  ready_.push_back(&s);
  s.cv_.notify_all();
}

template <class Waiters>
void Scheduler::release(Waiters& waiting) {
  for (Stream* w : waiting) grant(*w);
  waiting.clear();
}

template <class Objects>
void Scheduler::destroy(Objects& objects, Stream& s, GLuint name, const char* call) {
  std::lock_guard lock(mu_);
  auto it = objects.find(name);
  if (it == objects.end()) return;  // every rank may destroy what every rank created
  if (!it->second.waiting.empty())
    log_warn(s.name() + ": " + call + "(" + num(name) + ") while " +
             num(it->second.waiting.size()) + " client(s) wait on it; they go on");
  release(it->second.waiting);
  objects.erase(it);
}

void Scheduler::barrier_create(Stream& s, GLuint name, GLuint count) {
  std::lock_guard lock(mu_);
  auto [it, created] = barriers_.try_emplace(name);
  if (created) {
    it->second.count = count;
  } else if (it->second.count != count) {
    // Every rank creates the barriers it uses; the first one's count stands.
    log_warn(s.name() + ": glBarrierCreateCR(" + num(name) + ", " + num(count) +
             "): the barrier exists with count " + num(it->second.count) + "; that count stays");
  }
}

void Scheduler::barrier_destroy(Stream& s, GLuint name) {
  destroy(barriers_, s, name, "glBarrierDestroyCR");
}

bool Scheduler::barrier_exec(Stream& s, GLuint name) {
  std::unique_lock lock(mu_);
  auto it = barriers_.find(name);
  if (it == barriers_.end()) {
    log_error(s.name() + ": glBarrierExecCR(" + num(name) +
              "): no such barrier (glBarrierCreateCR it first); ignored");
    return true;
  }
  Barrier& b = it->second;
  std::size_t need = b.count ? b.count : streams_.size();
  if (b.waiting.size() + b.ghosts + 1 >= need) {
    release(b.waiting);
    b.ghosts = 0;
    return true;
  }
  b.waiting.push_back(&s);
  return park(lock, s, Stream::Wait::kBarrier, name);
}

void Scheduler::release_count_zero_barriers() {
  for (auto& [name, b] : barriers_) {
    if (b.count == 0 && !b.waiting.empty() && b.waiting.size() >= streams_.size())
      release(b.waiting);
  }
}

void Scheduler::semaphore_create(Stream& s, GLuint name, GLuint value) {
  std::lock_guard lock(mu_);
  auto [it, created] = semaphores_.try_emplace(name);
  if (created) {
    it->second.value = value;
  } else {
    log_info(s.name() + ": glSemaphoreCreateCR(" + num(name) +
             "): the semaphore exists; its value stays " + std::to_string(it->second.value));
  }
}

void Scheduler::semaphore_destroy(Stream& s, GLuint name) {
  destroy(semaphores_, s, name, "glSemaphoreDestroyCR");
}

bool Scheduler::semaphore_p(Stream& s, GLuint name) {
  std::unique_lock lock(mu_);
  auto it = semaphores_.find(name);
  if (it == semaphores_.end()) {
    log_error(s.name() + ": glSemaphorePCR(" + num(name) +
              "): no such semaphore (glSemaphoreCreateCR it first); ignored");
    return true;
  }
  Semaphore& m = it->second;
  if (m.waiting.empty() && m.value > 0) {
    --m.value;
    return true;
  }
  m.waiting.push_back(&s);
  return park(lock, s, Stream::Wait::kSemaphore, name);
}

void Scheduler::semaphore_v(Stream& s, GLuint name) {
  std::lock_guard lock(mu_);
  auto it = semaphores_.find(name);
  if (it == semaphores_.end()) {
    log_error(s.name() + ": glSemaphoreVCR(" + num(name) +
              "): no such semaphore (glSemaphoreCreateCR it first); ignored");
    return;
  }
  Semaphore& m = it->second;
  if (m.waiting.empty()) {
    ++m.value;
    return;
  }
  // The longest waiter passes; the value stays where it is.
  Stream* w = m.waiting.front();
  m.waiting.pop_front();
  grant(*w);
}

GLuint Scheduler::attach_window(Stream& s, const std::string& key, GLuint id_if_new, GLuint visual,
                                GLsizei width, GLsizei height, GLint tile,
                                const GLint tile_rect[4]) {
  bool created = false;
  GLuint id;
  {
    std::lock_guard lock(mu_);
    auto k = window_keys_.find(key);
    if (k == window_keys_.end()) {
      id = id_if_new;
      // A window id of one client's that another's tile window happens to use.
      while (windows_.count(id)) ++id;
      window_keys_[key] = id;
      Window& w = windows_[id];
      w.id = id;
      w.key = key;
      w.swaps[&s] = 0;
      created = true;
    } else {
      id = k->second;
      Window& w = windows_[id];
      // It takes part from the frame in progress: the next swap waits for its swap too.
      w.swaps.try_emplace(&s, w.done);
    }
  }
  if (created) {
    head_.crWindowCreate(id, visual, width, height);
    if (tile >= 0)
      head_.crWindowTile(id, tile, tile_rect[0], tile_rect[1], tile_rect[2], tile_rect[3]);
  }
  return id;
}

void Scheduler::detach_window(Stream& s, GLuint id) {
  bool destroy = false;
  std::vector<GLuint> to_swap;
  {
    std::lock_guard lock(mu_);
    auto it = windows_.find(id);
    if (it == windows_.end()) return;
    Window& w = it->second;
    w.swaps.erase(&s);
    erase_value(w.parked, &s);
    if (w.swaps.empty()) {
      window_keys_.erase(w.key);
      windows_.erase(it);
      destroy = true;
    } else {
      complete_swaps(&to_swap);
    }
  }
  if (destroy) head_.crWindowDestroy(id);
  for (GLuint w : to_swap) head_.crSwapBuffers(w, 0);
}

bool Scheduler::swap_complete(const Window& w) const {
  return std::all_of(w.swaps.begin(), w.swaps.end(),
                     [&](const auto& c) { return c.second > w.done; });
}

void Scheduler::complete_swaps(std::vector<GLuint>* to_swap) {
  for (auto& [id, w] : windows_) {
    if (w.swaps.empty() || !swap_complete(w)) continue;
    ++w.done;
    release(w.parked);
    to_swap->push_back(id);
  }
}

bool Scheduler::swap(Stream& s, GLuint id, GLuint flags) {
  std::unique_lock lock(mu_);
  auto it = windows_.find(id);
  if (it == windows_.end()) {
    lock.unlock();
    head_.crSwapBuffers(id, flags);  // the render SPU says what is wrong with it
    return true;
  }
  Window& w = it->second;
  std::uint64_t mine = ++w.swaps[&s];
  if (swap_complete(w)) {
    ++w.done;
    release(w.parked);
    lock.unlock();
    // The parked ones need the turn, which this stream holds until after the swap.
    head_.crSwapBuffers(id, flags);
    return true;
  }
  w.parked.push_back(&s);
  s.wait_swap_ = mine;
  return park(lock, s, Stream::Wait::kSwap, id);
}

GLuint Scheduler::new_context_id() {
  std::lock_guard lock(mu_);
  return next_context_++;
}

ConnectionCounters Scheduler::connection_totals() const {
  std::lock_guard lock(mu_);
  ConnectionCounters t = departed_;
  for (const Stream* s : streams_) add_stats(*s, &t);
  return t;
}

void Scheduler::add_stats(const Stream& s, ConnectionCounters* to) {
  if (!s.connection_) return;
  net::ConnectionStats st = s.connection_->stats();
  const net::ConnectionStats& j = s.at_join_;
  to->messages_sent += st.messages_sent - j.messages_sent;
  to->messages_received += st.messages_received - j.messages_received;
  to->bytes_sent_raw += st.bytes_sent_raw - j.bytes_sent_raw;
  to->bytes_sent_wire += st.bytes_sent_wire - j.bytes_sent_wire;
  to->bytes_received_raw += st.bytes_received_raw - j.bytes_received_raw;
  to->bytes_received_wire += st.bytes_received_wire - j.bytes_received_wire;
  to->parked_barrier_ns += s.parked_ns_[0];
  to->parked_semaphore_ns += s.parked_ns_[1];
  to->parked_swap_ns += s.parked_ns_[2];
}

std::string Scheduler::describe(const Stream& s) const {
  std::string d = s.name() + (s.gone_ ? " (gone)" : "") + ": ";
  switch (s.wait_) {
    case Stream::Wait::kBarrier: {
      auto it = barriers_.find(s.wait_name_);
      if (it == barriers_.end()) return d + "waits at barrier " + num(s.wait_name_);
      std::size_t need = it->second.count ? it->second.count : streams_.size();
      return d + "waits at barrier " + num(s.wait_name_) + " (" +
             num(it->second.waiting.size() + it->second.ghosts) + " of " + num(need) + " arrived)";
    }
    case Stream::Wait::kSemaphore: {
      auto it = semaphores_.find(s.wait_name_);
      if (it == semaphores_.end()) return d + "waits on semaphore " + num(s.wait_name_);
      return d + "waits on semaphore " + num(s.wait_name_) + " (value " +
             std::to_string(it->second.value) + ", " + num(it->second.waiting.size()) + " waiting)";
    }
    case Stream::Wait::kSwap: {
      std::string missing;
      auto it = windows_.find(s.wait_name_);
      if (it != windows_.end()) {
        for (const auto& [c, n] : it->second.swaps)
          if (n < s.wait_swap_) missing += (missing.empty() ? "" : ", ") + c->name();
      }
      return d + "waits for swap " + num(s.wait_swap_) + " of window " + num(s.wait_name_) +
             (missing.empty() ? "" : " (not swapped yet: " + missing + ")");
    }
    case Stream::Wait::kNone:
      break;
  }
  if (running_ == &s) return d + "running";
  if (std::find(ready_.begin(), ready_.end(), &s) != ready_.end()) return d + "ready";
  return d + "waiting for its client's next message";
}

std::string Scheduler::report() const {
  std::lock_guard lock(mu_);
  std::string r;
  for (const Stream* s : streams_) r += describe(*s) + "\n";
  return r;
}

void Scheduler::give_up(Stream& s) {
  if (s.wait_ == Stream::Wait::kBarrier) {
    auto it = barriers_.find(s.wait_name_);
    if (it != barriers_.end()) {
      erase_value(it->second.waiting, &s);
      if (it->second.count) ++it->second.ghosts;
    }
  } else if (s.wait_ == Stream::Wait::kSemaphore) {
    auto it = semaphores_.find(s.wait_name_);
    if (it != semaphores_.end()) erase_value(it->second.waiting, &s);
  }
  s.cancelled_ = true;
  s.cv_.notify_all();
}

void Scheduler::watchdog() {
  std::unique_lock lock(mu_);
  auto period = std::min<std::chrono::milliseconds>(options_.deadlock_timeout / 4,
                                                    std::chrono::milliseconds(1000));
  period = std::max<std::chrono::milliseconds>(period, std::chrono::milliseconds(10));
  while (!stopping_) {
    watchdog_cv_.wait_for(lock, period);
    if (stopping_) break;
    auto now = std::chrono::steady_clock::now();
    bool fresh = false;
    std::size_t parked = 0, gone = 0;
    for (Stream* s : streams_) {
      if (s->wait_ == Stream::Wait::kNone || s->granted_) continue;
      ++parked;
      if (s->gone_) ++gone;
      if (!s->reported_ && now - s->parked_at_ >= options_.deadlock_timeout) fresh = true;
    }
    if (fresh) {
      bool all = parked == streams_.size();
      std::string report = all ? "deadlock: every client's stream waits, for more than " +
                                     num(options_.deadlock_timeout.count()) + " ms:"
                               : "possible deadlock: streams have waited more than " +
                                     num(options_.deadlock_timeout.count()) + " ms:";
      for (Stream* s : streams_) {
        report += "\n  " + describe(*s);
        if (s->wait_ != Stream::Wait::kNone) s->reported_ = true;
      }
      log_error("crserver: " + report);
      if (all && gone == parked) {
        // Nobody is left to release them: their programs have ended.
        log_error("crserver: dropping the waiting streams of the " + num(gone) +
                  " client(s) that have gone away");
        for (Stream* s : streams_) {
          s->cancelled_ = true;
          s->cv_.notify_all();
        }
        continue;
      }
    }
    // A stream that has waited that long after its client went away is given up, whatever
    // the others do: a program drawing throughout must not find the server holding every
    // vanished client's connection, thread and queued messages.
    std::size_t given_up = 0;
    for (Stream* s : streams_) {
      if (s->wait_ == Stream::Wait::kNone || s->granted_ || s->cancelled_ || !s->gone_) continue;
      if (now - s->parked_at_ < options_.deadlock_timeout) continue;
      if (given_up++ < 5) log_error("crserver: giving up the waiting stream of " + describe(*s));
      give_up(*s);
    }
    if (given_up > 5)
      log_error("crserver: and " + num(given_up - 5) + " more client(s) that had gone away");
  }
}

}  // namespace tessera::server
