#include "window_show.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "tessera/log.h"

namespace tessera::pack {
namespace {

// A mask's lowest set bit and its number of bits (TrueColor masks are contiguous).
void mask_shape(std::uint32_t mask, int* shift, int* width) {
  *shift = 0;
  *width = 0;
  if (!mask) return;
  while (!(mask & 1u)) {
    mask >>= 1;
    ++*shift;
  }
  while (mask & 1u) {
    mask >>= 1;
    ++*width;
  }
}

// Bilinear in both directions, in 8.8 fixed point: a wall's mural shown in a smaller window
// keeps thin lines visible where nearest-pixel picking would drop them.
void sample(const std::uint8_t* rgba, int w, int h, int ox, int oy, int out_w, int out_h,
            std::uint8_t out[3]) {
  if (w == out_w && h == out_h) {
    std::memcpy(out, rgba + (std::size_t(oy) * w + ox) * 4, 3);
    return;
  }
  auto at = [&](int dst, int dst_n, int src_n, int* i0, int* f) {
    // Pixel centres map to pixel centres.
    long long num = (2LL * dst + 1) * src_n - dst_n;
    long long pos = std::max(0LL, num * 128 / dst_n);  // src position * 256
    *i0 = std::min(int(pos >> 8), src_n - 1);
    *f = *i0 == src_n - 1 ? 0 : int(pos & 255);
  };
  int x0, fx, y0, fy;
  at(ox, out_w, w, &x0, &fx);
  at(oy, out_h, h, &y0, &fy);
  const int x1 = std::min(x0 + 1, w - 1), y1 = std::min(y0 + 1, h - 1);
  const std::uint8_t* p00 = rgba + (std::size_t(y0) * w + x0) * 4;
  const std::uint8_t* p01 = rgba + (std::size_t(y0) * w + x1) * 4;
  const std::uint8_t* p10 = rgba + (std::size_t(y1) * w + x0) * 4;
  const std::uint8_t* p11 = rgba + (std::size_t(y1) * w + x1) * 4;
  for (int c = 0; c < 3; ++c) {
    int top = p00[c] * (256 - fx) + p01[c] * fx;
    int bottom = p10[c] * (256 - fx) + p11[c] * fx;
    out[c] = std::uint8_t((top * (256 - fy) + bottom * fy + (1 << 15)) >> 16);
  }
}

}  // namespace

WindowShow::~WindowShow() {
  if (conn_) xcb_disconnect(conn_);
}

bool WindowShow::due() {
  if (!on_ || failed_) return false;
  auto now = std::chrono::steady_clock::now();
  if (max_fps_ > 0 && shown_once_ && now - last_ < std::chrono::microseconds(1000000 / max_fps_))
    return false;
  last_ = now;
  shown_once_ = true;
  return true;
}

void WindowShow::fail(const std::string& why) {
  failed_ = true;
  log_warn(what_ + " will not show the picture: " + why);
}

bool WindowShow::connect(const char* display) {
  if (conn_ && display_ == (display ? display : "")) return true;
  if (conn_) xcb_disconnect(conn_);
  display_ = display ? display : "";
  conn_ = xcb_connect(display, nullptr);
  gc_ = 0;
  formats_.clear();
  if (xcb_connection_has_error(conn_)) {
    xcb_disconnect(conn_);
    conn_ = nullptr;
    fail("cannot connect to X display '" + display_ + "'");
    return false;
  }
  return true;
}

bool WindowShow::format_of(std::uint32_t window, Format* f) {
  xcb_generic_error_t* err = nullptr;
  xcb_get_window_attributes_reply_t* attr =
      xcb_get_window_attributes_reply(conn_, xcb_get_window_attributes(conn_, window), &err);
  std::free(err);
  // Not a window (a GLX pixmap) or one that is gone: nothing to show it in.
  if (!attr || attr->_class != XCB_WINDOW_CLASS_INPUT_OUTPUT) {
    std::free(attr);
    return false;
  }
  // The window's visual, and its depth: the setup lists each visual under its depth.
  const xcb_setup_t* setup = xcb_get_setup(conn_);
  const xcb_visualtype_t* visual = nullptr;
  for (auto s = xcb_setup_roots_iterator(setup); s.rem && !visual; xcb_screen_next(&s))
    for (auto d = xcb_screen_allowed_depths_iterator(s.data); d.rem && !visual; xcb_depth_next(&d))
      for (auto v = xcb_depth_visuals_iterator(d.data); v.rem; xcb_visualtype_next(&v))
        if (v.data->visual_id == attr->visual) {
          visual = v.data;
          f->depth = d.data->depth;
          break;
        }
  std::free(attr);
  return visual_format(visual, window, f);
}

bool WindowShow::pixmap_format_of(std::uint32_t pixmap, Format* f) {
  xcb_generic_error_t* err = nullptr;
  xcb_get_geometry_reply_t* geo =
      xcb_get_geometry_reply(conn_, xcb_get_geometry(conn_, pixmap), &err);
  std::free(err);
  if (!geo) return false;  // freed by the program: nothing to put the picture into
  f->depth = geo->depth;
  const xcb_window_t root = geo->root;
  std::free(geo);
  // A pixmap has no visual; its pixels mean what the screen's TrueColor visual of its depth
  // says (the root window's when it has that depth).
  const xcb_setup_t* setup = xcb_get_setup(conn_);
  const xcb_visualtype_t* visual = nullptr;
  for (auto s = xcb_setup_roots_iterator(setup); s.rem && !visual; xcb_screen_next(&s)) {
    if (s.data->root != root) continue;
    for (auto d = xcb_screen_allowed_depths_iterator(s.data); d.rem; xcb_depth_next(&d)) {
      if (d.data->depth != f->depth) continue;
      for (auto v = xcb_depth_visuals_iterator(d.data); v.rem; xcb_visualtype_next(&v)) {
        const bool true_color = v.data->_class == XCB_VISUAL_CLASS_TRUE_COLOR;
        if (v.data->visual_id == s.data->root_visual || (true_color && !visual)) visual = v.data;
      }
    }
  }
  return visual_format(visual, pixmap, f);
}

bool WindowShow::visual_format(const xcb_visualtype_t* visual, std::uint32_t drawable, Format* f) {
  const xcb_setup_t* setup = xcb_get_setup(conn_);
  f->lsb_first = setup->image_byte_order == XCB_IMAGE_ORDER_LSB_FIRST;
  f->bits = 0;
  for (auto it = xcb_setup_pixmap_formats_iterator(setup); it.rem; xcb_format_next(&it))
    if (visual && it.data->depth == f->depth) {
      f->bits = it.data->bits_per_pixel;
      f->pad = it.data->scanline_pad;
    }
  const bool ok = visual &&
                  (visual->_class == XCB_VISUAL_CLASS_TRUE_COLOR ||
                   visual->_class == XCB_VISUAL_CLASS_DIRECT_COLOR) &&
                  (f->bits == 16 || f->bits == 24 || f->bits == 32) && f->pad >= 8 &&
                  f->pad % 8 == 0;
  if (!ok) {
    char id[16];
    std::snprintf(id, sizeof id, "%x", drawable);
    fail(std::string("drawable 0x") + id +
         " has a visual that is not TrueColor at 16, 24 or 32 bits a pixel");
    return false;
  }
  f->masks[0] = visual->red_mask;
  f->masks[1] = visual->green_mask;
  f->masks[2] = visual->blue_mask;
  for (int c = 0; c < 3; ++c) mask_shape(f->masks[c], &f->shifts[c], &f->widths[c]);
  return true;
}

void WindowShow::encode(const Format& f, const std::uint8_t* rgba, int width, int height, int out_w,
                        int out_h) {
  const int bytes = f.bits / 8;
  const std::size_t stride =
      (std::size_t(out_w) * bytes + f.pad / 8 - 1) / (f.pad / 8) * (f.pad / 8);
  image_.resize(stride * std::size_t(out_h));
  if (width == out_w && height == out_h && f.bits == 32 && f.lsb_first && f.masks[0] == 0xFF0000u &&
      f.masks[1] == 0xFF00u && f.masks[2] == 0xFFu) {
    // The common case (a 24-bit TrueColor window, no scaling): bytes B, G, R, X.
    for (int y = 0; y < out_h; ++y) {
      const std::uint8_t* src = rgba + std::size_t(y) * std::size_t(width) * 4;
      std::uint8_t* row = image_.data() + stride * std::size_t(y);
      for (int x = 0; x < out_w; ++x, src += 4, row += 4) {
        row[0] = src[2];
        row[1] = src[1];
        row[2] = src[0];
        row[3] = 0;
      }
    }
    return;
  }
  for (int y = 0; y < out_h; ++y) {
    std::uint8_t* row = image_.data() + stride * std::size_t(y);
    for (int x = 0; x < out_w; ++x) {
      std::uint8_t c[3];
      sample(rgba, width, height, x, y, out_w, out_h, c);
      std::uint32_t v = 0;
      for (int i = 0; i < 3; ++i)
        v |= (std::uint32_t(c[i]) >> (8 - std::min(8, f.widths[i])) << f.shifts[i]) & f.masks[i];
      std::uint8_t* p = row + std::size_t(x) * bytes;
      for (int b = 0; b < bytes; ++b)
        p[f.lsb_first ? b : bytes - 1 - b] = std::uint8_t(v >> (8 * b));
    }
  }
}

bool WindowShow::put(const char* display, std::uint32_t window, const std::uint8_t* rgba, int width,
                     int height, int win_w, int win_h) {
  if (!on_ || failed_ || width < 1 || height < 1 || !window || win_w < 1 || win_h < 1) return false;
  if (!connect(display)) return false;
  drop_errors();
  // A window's visual never changes: asked once (two round trips), then every frame is
  // requests only.
  auto it = formats_.find(window);
  if (it == formats_.end()) {
    Format f;
    if (!format_of(window, &f)) return false;
    if (formats_.size() > 64) formats_.clear();  // windows long gone
    it = formats_.emplace(window, f).first;
  }
  // No round trip: the X server takes the picture in order, before anything the program
  // asks of it after the swap (a screenshot included), and a full socket holds the program
  // back. The errors of a window gone meanwhile are dropped at the next put.
  return put_image(window, it->second, rgba, width, height, win_w, win_h);
}

bool WindowShow::put_pixmap(const char* display, std::uint32_t pixmap, const std::uint8_t* rgba,
                            int width, int height, int pix_w, int pix_h) {
  if (!on_ || failed_ || width < 1 || height < 1 || !pixmap || pix_w < 1 || pix_h < 1) return false;
  if (!connect(display)) return false;
  drop_errors();
  // Asked every time: a pixmap id may be freed and given out again with another depth, and
  // GL's updates of a pixmap are rare (glFinish, glXWaitGL, a release).
  Format f;
  if (!pixmap_format_of(pixmap, &f)) return false;
  if (!put_image(pixmap, f, rgba, width, height, pix_w, pix_h)) return false;
  xcb_get_input_focus_reply_t* sync =
      xcb_get_input_focus_reply(conn_, xcb_get_input_focus(conn_), nullptr);
  std::free(sync);
  return true;
}

bool WindowShow::put_image(std::uint32_t drawable, const Format& f, const std::uint8_t* rgba,
                           int width, int height, int out_w, int out_h) {
  if (!gc_ || gc_depth_ != f.depth) {
    // A GC serves every drawable of its depth (and root), so one does for all of them.
    if (gc_) xcb_free_gc(conn_, gc_);
    gc_ = xcb_generate_id(conn_);
    xcb_create_gc(conn_, gc_, drawable, 0, nullptr);
    gc_depth_ = f.depth;
  }
  encode(f, rgba, width, height, out_w, out_h);
  const std::size_t stride = image_.size() / std::size_t(out_h);
  // A request carries at most the server's maximum length (in 4-byte units), header
  // included: the picture goes in strips of whole rows.
  const std::size_t max_bytes = std::size_t(xcb_get_maximum_request_length(conn_)) * 4;
  const int rows = int(std::max<std::size_t>(1, (max_bytes - 64) / stride));
  for (int y = 0; y < out_h; y += rows) {
    int n = std::min(rows, out_h - y);
    xcb_put_image(conn_, XCB_IMAGE_FORMAT_Z_PIXMAP, drawable, gc_, std::uint16_t(out_w),
                  std::uint16_t(n), 0, std::int16_t(y), 0, f.depth,
                  std::uint32_t(stride * std::size_t(n)), image_.data() + stride * std::size_t(y));
  }
  xcb_flush(conn_);
  if (xcb_connection_has_error(conn_)) {
    fail("the connection to X display '" + display_ + "' broke");
    return false;
  }
  ++shown_;
  return true;
}

void WindowShow::drop_errors() {
  while (xcb_generic_event_t* e = xcb_poll_for_event(conn_)) {
    // An error names the window it was about: its format is asked again if it comes back.
    if (e->response_type == 0)
      formats_.erase(reinterpret_cast<xcb_generic_error_t*>(e)->resource_id);
    std::free(e);
  }
}

}  // namespace tessera::pack
