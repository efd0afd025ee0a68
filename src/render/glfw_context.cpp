#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>


#include "render/gl_context.h"

namespace lucent {

GlContextInfo query_current_context_info();  // gl_util.cpp

namespace {

std::string g_glfw_error;
void on_glfw_error(int, const char* description) { g_glfw_error = description ? description : "unknown"; }

class GlfwWindow final : public GlWindow {
 public:
  explicit GlfwWindow(GLFWwindow* w) : window_(w) {
    glfwMakeContextCurrent(window_);
    info_ = query_current_context_info();
  }
  ~GlfwWindow() override {
    glfwDestroyWindow(window_);
    glfwTerminate();
  }
  GlfwWindow(const GlfwWindow&) = delete;
  GlfwWindow& operator=(const GlfwWindow&) = delete;

  Status make_current() override {
    glfwMakeContextCurrent(window_);
    return {};
  }
  GlContextInfo info() const override { return info_; }
  void swap_buffers() override { glfwSwapBuffers(window_); }
  GLFWwindow* handle() const override { return window_; }
  bool should_close() const override { return glfwWindowShouldClose(window_); }
  void poll_events() override { glfwPollEvents(); }
  void framebuffer_size(int& width, int& height) const override { glfwGetFramebufferSize(window_, &width, &height); }

 private:
  GLFWwindow* window_;
  GlContextInfo info_;
};

}  // namespace

Result<std::unique_ptr<GlWindow>> create_window(int width, int height, const std::string& title,
                                                const GlRequest& request) {
  glfwSetErrorCallback(on_glfw_error);
  if (!glfwInit())
    return Error::runtime("GLFW: cannot initialise (" + g_glfw_error + "); a window needs a display (DISPLAY, or xvfb-run)");
  const int versions[][2] = {{4, 5}, {4, 3}, {3, 3}};
  for (const auto& v : versions) {
    if (v[0] < request.min_major || (v[0] == request.min_major && v[1] < request.min_minor)) continue;
    glfwDefaultWindowHints();
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, v[0]);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, v[1]);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    glfwWindowHint(GLFW_OPENGL_DEBUG_CONTEXT, request.debug ? GLFW_TRUE : GLFW_FALSE);
    if (GLFWwindow* w = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr))
      return std::unique_ptr<GlWindow>(new GlfwWindow(w));
  }
  glfwTerminate();
  return Error::runtime("GLFW: could not create a window with an OpenGL core context (" + g_glfw_error + ")");
}

}  // namespace lucent
