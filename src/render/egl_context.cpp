#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cstring>

#include "render/gl.h"
#include "render/gl_context.h"

namespace lucent {

GlContextInfo query_current_context_info();  // gl_util.cpp

namespace {

const char* egl_error_name(EGLint e) {
  switch (e) {
    case EGL_SUCCESS: return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    default: return "EGL error";
  }
}

class EglContext final : public GlContext {
 public:
  EglContext(EGLDisplay d, EGLContext c, GlContextInfo info) : display_(d), context_(c), info_(std::move(info)) {}
  ~EglContext() override {
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(display_, context_);
    eglTerminate(display_);
  }
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  Status make_current() override {
    if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_))
      return Error::runtime(std::string("EGL: eglMakeCurrent failed (") + egl_error_name(eglGetError()) + ")");
    return {};
  }
  GlContextInfo info() const override { return info_; }

 private:
  EGLDisplay display_;
  EGLContext context_;
  GlContextInfo info_;
};

bool has_extension(const char* list, const char* name) {
  if (!list) return false;
  const size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)); p += n)
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  return false;
}

}  // namespace

Result<std::unique_ptr<GlContext>> create_offscreen_context(const GlRequest& request) {
  EGLDisplay display = EGL_NO_DISPLAY;
  const char* client_ext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (has_extension(client_ext, "EGL_MESA_platform_surfaceless")) {
    auto get_platform_display =
        reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (get_platform_display) display = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  }
  if (display == EGL_NO_DISPLAY) display = eglGetDisplay(EGL_DEFAULT_DISPLAY);
  if (display == EGL_NO_DISPLAY) return Error::runtime("EGL: no display is available (is Mesa's libegl-mesa0 installed?)");
  EGLint egl_major = 0, egl_minor = 0;
  if (!eglInitialize(display, &egl_major, &egl_minor))
    return Error::runtime(std::string("EGL: eglInitialize failed (") + egl_error_name(eglGetError()) + ")");
  if (!eglBindAPI(EGL_OPENGL_API)) {
    eglTerminate(display);
    return Error::runtime("EGL: the display has no desktop OpenGL");
  }
  const EGLint config_attribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
  EGLConfig config = nullptr;
  EGLint nconfig = 0;
  const bool have_config = eglChooseConfig(display, config_attribs, &config, 1, &nconfig) && nconfig > 0;

  const int versions[][2] = {{4, 5}, {4, 3}, {3, 3}};
  for (const auto& v : versions) {
    if (v[0] < request.min_major || (v[0] == request.min_major && v[1] < request.min_minor)) continue;
    const EGLint ctx_attribs[] = {EGL_CONTEXT_MAJOR_VERSION, v[0], EGL_CONTEXT_MINOR_VERSION, v[1],
                                  EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                  EGL_CONTEXT_OPENGL_DEBUG, request.debug ? EGL_TRUE : EGL_FALSE, EGL_NONE};
    EGLContext ctx = eglCreateContext(display, have_config ? config : EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, ctx_attribs);
    if (ctx == EGL_NO_CONTEXT) continue;
    if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx)) {
      eglDestroyContext(display, ctx);
      continue;
    }
    GlContextInfo info = query_current_context_info();
    return std::unique_ptr<GlContext>(new EglContext(display, ctx, std::move(info)));
  }
  eglTerminate(display);
  return Error::runtime("EGL: could not create an OpenGL " + std::to_string(request.min_major) + "." +
                        std::to_string(request.min_minor) + " core context (or newer)");
}

}  // namespace lucent
