#pragma once

// CR_SERVER_SLOTS=DIR: processes that run at the same time each get servers of their own.
//
// A crserver keys a window that shows no tile by the client's own window id, and every
// client of a wall shares "tile T": two programs against the same servers draw into the
// same windows. A test runner that starts many programs at once (piglit) can therefore
// start one set of servers per concurrent slot and describe each in a file DIR/slot-K whose
// text is CR_SPU_OPTIONS items ("pack.server=tcp://127.0.0.1:7001", one item per line or
// separated by ';'). Each program takes the first slot no other process holds, with an
// exclusive flock that lasts until it exits, and waits while all are taken.

#include <functional>
#include <string>

namespace tessera {

struct ServerSlot {
  int fd = -1;          // holds the lock; -1 when no slot is held
  std::string path;     // DIR/slot-K
  std::string options;  // the file's items, joined by ';'
};

// Takes the first free DIR/slot-* file (slot-2 before slot-10) and reads its options.
// Blocks while every slot is held; on_wait runs once when it starts to wait. False with
// *error when DIR cannot be read or has no slot-* file. The lock's descriptor is not
// inherited across exec: a program that a slot holder starts takes a slot of its own.
bool take_server_slot(const std::string& dir, ServerSlot* out, std::string* error,
                      const std::function<void()>& on_wait = {});

// Gives the slot back (the faker never does: a process's slot lasts until it exits).
void release_server_slot(ServerSlot* slot);

// Options with a slot's items after them (so the slot's value of an option wins).
std::string append_options(const std::string& options, const std::string& more);

}  // namespace tessera
