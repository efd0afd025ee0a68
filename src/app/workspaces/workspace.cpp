#include "app/workspaces/workspace.h"
#include "core/platform.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>


#include "app/gl_image.h"
#include "io/image_io.h"

namespace lucent::cli::app {

void Job::start(const std::string& name, std::function<Status()> work) {
  if (running) return;
  if (thread.joinable()) thread.join();
  cancel = false;
  fraction = 0;
  running = true;
  {
    std::lock_guard<std::mutex> lock(m);
    phase = name;
    result.clear();
  }
  thread = std::thread([this, name, work = std::move(work)] {
    // Below the UI thread: the threads this one starts (the AO and candidate workers) inherit the
    // nice value, so the window keeps its frames while the work takes the rest of the cores.
    platform::lower_thread_priority(10);
    const auto t0 = std::chrono::steady_clock::now();
    Status s = work();
    std::lock_guard<std::mutex> lock(m);
    char buf[64];
    std::snprintf(buf, sizeof buf, " (%.1f s)", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    result = s ? name + ": done" + buf : name + ": " + s.error().message;
    std::printf("lucent app: %s\n", result.c_str());  // the log of what the window showed
    std::fflush(stdout);
    running = false;
  });
}

void Job::progress(const char* p, double f) {
  std::lock_guard<std::mutex> lock(m);
  phase = p;
  fraction = f;
}

void Job::set_result(std::string r) {
  std::lock_guard<std::mutex> lock(m);
  result = std::move(r);
}

Job::~Job() {
  cancel = true;
  if (thread.joinable()) thread.join();
}

void Picture::show(const std::filesystem::path& f, float max_w) {
  std::error_code ec;
  if (!std::filesystem::exists(f, ec)) {
    ImGui::TextDisabled("(%s not made yet)", f.filename().c_str());
    return;
  }
  const auto t = std::filesystem::last_write_time(f, ec);
  if ((f != file || t != stamp) && !pending.valid()) {
    pending = std::async(std::launch::async, [f, width = int(max_w)]() -> Result<Image> {
      Result<Image> img = read_image(f);
      if (!img) return img;
      return shrink_to_width(std::move(img).value(), width);
    });
    file = f;
    stamp = t;
  }
  if (pending.valid() && pending.wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
    Result<Image> img = pending.get();
    if (img) {
      texture = upload_image(*img, texture);
      w = img->width;
      h = img->height;
    }
  }
  if (texture == 0) {
    ImGui::TextDisabled("(loading %s)", f.filename().c_str());
    return;
  }
  const float s = std::min(1.0f, max_w / float(std::max(1, w)));
  ImGui::Image(reinterpret_cast<ImTextureID>(static_cast<intptr_t>(texture)), ImVec2(float(w) * s, float(h) * s));
}

std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

}  // namespace lucent::cli::app
