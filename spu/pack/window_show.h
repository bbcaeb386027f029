#pragma once

// The program's own X window shows what the servers drew: after a swap the client reads the
// frame back (crReadFrame) and puts it into the window, scaled to the window's size.
//
// It talks to the X server over a connection of its own (XCB): the program's Display is
// never used from here, and a window that is gone (or a drawable that is no window: a GLX
// pixmap) comes back as an error on that connection, never as an X error in the program's
// error handler. A window's visual is asked once; after that a frame is requests only.

#include <xcb/xcb.h>

#include <chrono>
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace tessera::pack {

class WindowShow {
 public:
  // `max_fps` 0 shows every swap; otherwise a swap sooner than 1/max_fps after the last
  // shown one is not shown (its picture comes with the next swap that is).
  // The largest `show_fps` an SPU option may give.
  static constexpr long long kMaxFps = 1000;
  // `what` names the drawables shown in the log when showing fails ("the program's window").
  WindowShow(bool on, int max_fps, std::string what = "the program's window")
      : on_(on), max_fps_(max_fps), what_(std::move(what)) {}
  ~WindowShow();
  WindowShow(const WindowShow&) = delete;
  WindowShow& operator=(const WindowShow&) = delete;

  bool on() const { return on_; }
  // Whether the swap being made now is one to show; counts it as shown when it is.
  bool due();
  // Puts `rgba` (width x height, 4 bytes a pixel, the top row first) into X window `window`
  // of the X display named `display`, scaled to the window's size win_w x win_h (as the
  // caller measured it at the swap). False (once said why in the log) when it cannot; the
  // program goes on either way.
  bool put(const char* display, std::uint32_t window, const std::uint8_t* rgba, int width,
           int height, int win_w, int win_h);

  // Puts `rgba` into X pixmap `pixmap` (a GLX pixmap's front buffer), scaled to pix_w x
  // pix_h, and waits until the X server has it: the program's next X request (an XCopyArea
  // of the pixmap, an XGetImage) comes on another connection and must find it there. The
  // pixmap's visual is the screen's TrueColor one of the pixmap's depth.
  bool put_pixmap(const char* display, std::uint32_t pixmap, const std::uint8_t* rgba, int width,
                  int height, int pix_w, int pix_h);

  std::uint64_t shown() const { return shown_; }

 private:
  struct Format {
    std::uint8_t depth = 0, bits = 0, pad = 0;
    std::uint32_t masks[3] = {};
    int shifts[3] = {}, widths[3] = {};
    bool lsb_first = true;
  };
  bool connect(const char* display);
  bool format_of(std::uint32_t window, Format* f);
  bool pixmap_format_of(std::uint32_t pixmap, Format* f);
  bool visual_format(const xcb_visualtype_t* visual, std::uint32_t drawable, Format* f);
  bool put_image(std::uint32_t drawable, const Format& f, const std::uint8_t* rgba, int width,
                 int height, int out_w, int out_h);
  void drop_errors();
  void encode(const Format& f, const std::uint8_t* rgba, int width, int height, int out_w,
              int out_h);
  void fail(const std::string& why);

  bool on_;
  int max_fps_;
  std::string what_;
  std::chrono::steady_clock::time_point last_{};
  bool shown_once_ = false;
  xcb_connection_t* conn_ = nullptr;
  std::string display_;
  bool failed_ = false;
  std::uint32_t gc_ = 0;
  std::uint8_t gc_depth_ = 0;
  std::map<std::uint32_t, Format> formats_;  // by window
  std::vector<std::uint8_t> image_;
  std::uint64_t shown_ = 0;
};

}  // namespace tessera::pack
