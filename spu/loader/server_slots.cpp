#include "tessera/spu/server_slots.h"

#include <dirent.h>
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <thread>
#include <vector>

#include "tessera/text.h"

namespace tessera {

namespace {

bool list_slots(const std::string& dir, std::vector<std::string>* names, std::string* error) {
  DIR* d = opendir(dir.c_str());
  if (!d) {
    *error = "CR_SERVER_SLOTS=" + dir + ": " + std::strerror(errno);
    return false;
  }
  names->clear();
  while (dirent* e = readdir(d)) {
    if (std::strncmp(e->d_name, "slot-", 5) == 0) names->push_back(e->d_name);
  }
  closedir(d);
  // Shorter names first, so slot-2 comes before slot-10.
  std::sort(names->begin(), names->end(), [](const std::string& a, const std::string& b) {
    return a.size() != b.size() ? a.size() < b.size() : a < b;
  });
  if (names->empty()) {
    *error = "CR_SERVER_SLOTS=" + dir + " holds no slot-* file";
    return false;
  }
  return true;
}

bool read_options(int fd, std::string* text) {
  text->clear();
  char buf[4096];
  ssize_t n;
  while ((n = pread(fd, buf, sizeof buf, static_cast<off_t>(text->size()))) > 0)
    text->append(buf, static_cast<std::size_t>(n));
  return n == 0;
}

}  // namespace

bool take_server_slot(const std::string& dir, ServerSlot* out, std::string* error,
                      const std::function<void()>& on_wait) {
  bool waited = false;
  for (;;) {
    std::vector<std::string> names;
    if (!list_slots(dir, &names, error)) return false;
    for (const std::string& name : names) {
      std::string path = dir + "/" + name;
      int fd = open(path.c_str(), O_RDONLY | O_CLOEXEC);
      if (fd < 0) continue;  // removed since the listing: the next one will do
      if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
        close(fd);
        continue;
      }
      std::string text;
      if (!read_options(fd, &text)) {
        *error = "cannot read " + path + ": " + std::strerror(errno);
        close(fd);
        return false;
      }
      std::vector<std::string> items;
      for (const std::string& line : split(text, '\n')) {
        for (const std::string& item : split(line, ';')) items.push_back(item);
      }
      out->fd = fd;
      out->path = path;
      out->options = join(items, ";");
      return true;
    }
    if (!waited && on_wait) on_wait();
    waited = true;
    // A lock cannot be waited for on several files at once; slots are held for a whole
    // program's run, so polling costs nothing that matters.
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

void release_server_slot(ServerSlot* slot) {
  if (slot->fd >= 0) close(slot->fd);
  slot->fd = -1;
}

std::string append_options(const std::string& options, const std::string& more) {
  if (options.empty()) return more;
  if (more.empty()) return options;
  return options + ";" + more;
}

}  // namespace tessera
