// crimgcmp A.png B.png [--tol T] [--max-bad N] [--diff D.png]
//
// Compares two images pixel by pixel on RGB (alpha is ignored: it depends on the visual a
// program got, not on what it drew). A pixel is bad when any channel differs by more than T.
// Exit status: 0 if bad <= N, 1 if not, 2 if an image is unreadable or the sizes differ, so
// scripts can tell "different picture" from "no picture".
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>

#include "png_io.h"

namespace {

constexpr int kExitSame = 0;
constexpr int kExitDifferent = 1;
constexpr int kExitTrouble = 2;

[[noreturn]] void usage(const char* message) {
  if (message) std::fprintf(stderr, "crimgcmp: %s\n", message);
  std::fprintf(stderr, "usage: crimgcmp A.png B.png [--tol T] [--max-bad N] [--diff D.png]\n");
  std::exit(kExitTrouble);
}

long parse_count(std::string_view flag, const char* text) {
  long value = 0;
  std::string_view s(text);
  auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (ec != std::errc() || end != s.data() + s.size() || value < 0) {
    std::fprintf(stderr, "crimgcmp: %.*s wants a non-negative integer, got '%s'\n",
                 static_cast<int>(flag.size()), flag.data(), text);
    std::exit(kExitTrouble);
  }
  return value;
}

}  // namespace

int main(int argc, char** argv) {
  const char* paths[2] = {nullptr, nullptr};
  int npaths = 0;
  long tol = 0;
  long max_bad = 0;
  const char* diff_path = nullptr;
  for (int i = 1; i < argc; ++i) {
    std::string_view arg(argv[i]);
    auto value = [&]() -> const char* {
      if (i + 1 >= argc) usage((std::string(arg) + " needs a value").c_str());
      return argv[++i];
    };
    if (arg == "--tol") {
      tol = parse_count(arg, value());
    } else if (arg == "--max-bad") {
      max_bad = parse_count(arg, value());
    } else if (arg == "--diff") {
      diff_path = value();
    } else if (arg == "-h" || arg == "--help") {
      usage(nullptr);
    } else if (arg.starts_with("--")) {
      usage(("unknown option " + std::string(arg)).c_str());
    } else if (npaths < 2) {
      paths[npaths++] = argv[i];
    } else {
      usage("too many images");
    }
  }
  if (npaths != 2) usage("two images needed");

  tessera::png::Image a, b;
  std::string error;
  if (!tessera::png::read(paths[0], &a, &error) || !tessera::png::read(paths[1], &b, &error)) {
    std::printf("unreadable: %s\n", error.c_str());
    return kExitTrouble;
  }
  if (a.width != b.width || a.height != b.height) {
    std::printf("size mismatch %ux%u vs %ux%u\n", a.width, a.height, b.width, b.height);
    return kExitTrouble;
  }

  const size_t npixels = size_t{a.width} * a.height;
  size_t bad = 0;
  int max_diff = 0;
  double sum_sq = 0;
  // Differing pixels in red on a dimmed copy of A, so the eye finds them at once.
  tessera::png::Image diff = a;
  for (size_t i = 0; i < npixels; ++i) {
    const uint8_t* pa = &a.rgba[i * 4];
    const uint8_t* pb = &b.rgba[i * 4];
    int pixel_diff = 0;
    for (int c = 0; c < 3; ++c) {
      int d = std::abs(int{pa[c]} - int{pb[c]});
      pixel_diff = std::max(pixel_diff, d);
      sum_sq += double(d) * d;
    }
    max_diff = std::max(max_diff, pixel_diff);
    uint8_t* pd = &diff.rgba[i * 4];
    if (pixel_diff > tol) {
      ++bad;
      pd[0] = 255, pd[1] = 0, pd[2] = 0;
    } else {
      for (int c = 0; c < 3; ++c) pd[c] = static_cast<uint8_t>(pa[c] * 2 / 5);
    }
    pd[3] = 255;
  }
  const double rmse = npixels ? std::sqrt(sum_sq / (3.0 * npixels)) : 0.0;
  const double percent = npixels ? 100.0 * bad / npixels : 0.0;
  if (rmse == 0) {
    std::printf("%ux%u bad=%zu (%.3f%%) maxdiff=%d rmse=0.000 psnr=inf\n", a.width, a.height, bad,
                percent, max_diff);
  } else {
    std::printf("%ux%u bad=%zu (%.3f%%) maxdiff=%d rmse=%.3f psnr=%.2fdB\n", a.width, a.height, bad,
                percent, max_diff, rmse, 20 * std::log10(255.0 / rmse));
  }
  if (diff_path && !tessera::png::write(diff_path, diff, tessera::png::Channels::kRgb, &error)) {
    std::fprintf(stderr, "crimgcmp: cannot write diff: %s\n", error.c_str());
    return kExitTrouble;
  }
  return bad <= static_cast<size_t>(max_bad) ? kExitSame : kExitDifferent;
}
