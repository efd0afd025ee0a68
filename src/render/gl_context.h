// One interface for the two places Lucent draws: an EGL surfaceless context for batch work and
// tests (no display needed; Mesa llvmpipe here), and a GLFW window for the application.
#pragma once

#include <memory>
#include <string>

#include "core/result.h"

struct GLFWwindow;

namespace lucent {

struct GlContextInfo {
  int major = 0, minor = 0;
  std::string vendor, renderer, version;
};

class GlContext {
 public:
  virtual ~GlContext() = default;
  virtual Status make_current() = 0;
  virtual GlContextInfo info() const = 0;
  // Presents the back buffer (a window); offscreen contexts have nothing to present.
  virtual void swap_buffers() {}
};

struct GlRequest {
  // Tried in order: 4.5 core, then 3.3 core, unless a minimum is asked for.
  int min_major = 3, min_minor = 3;
  bool debug = false;
};

// EGL on the surfaceless platform (EGL_MESA_platform_surfaceless), falling back to the default
// display. Drawing goes to framebuffer objects.
Result<std::unique_ptr<GlContext>> create_offscreen_context(const GlRequest& request = {});

class GlWindow : public GlContext {
 public:
  virtual GLFWwindow* handle() const = 0;
  virtual bool should_close() const = 0;
  virtual void poll_events() = 0;
  virtual void framebuffer_size(int& width, int& height) const = 0;
};

// A GLFW window with an OpenGL core context (needs a display: X11, or Xvfb in tests).
Result<std::unique_ptr<GlWindow>> create_window(int width, int height, const std::string& title,
                                                const GlRequest& request = {});

}  // namespace lucent
