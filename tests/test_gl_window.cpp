// The GLFW window implementation of GlContext (needs a display: CTest runs it under xvfb-run).
#include <gtest/gtest.h>

#include "render/gl.h"
#include "render/gl_context.h"

namespace lucent {
namespace {

TEST(GlWindow, OpensWithACoreContextAndPresents) {
  Result<std::unique_ptr<GlWindow>> w = create_window(96, 64, "lucent test");
  ASSERT_TRUE(w.ok()) << w.error().message;
  GlWindow& win = **w;
  const GlContextInfo info = win.info();
  EXPECT_TRUE(info.major > 3 || (info.major == 3 && info.minor >= 3)) << info.version;
  int fw = 0, fh = 0;
  win.framebuffer_size(fw, fh);
  EXPECT_EQ(fw, 96);
  EXPECT_EQ(fh, 64);
  glViewport(0, 0, fw, fh);
  glClearColor(0.2f, 0.4f, 0.6f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT);
  unsigned char px[4] = {0, 0, 0, 0};
  glReadBuffer(GL_BACK);
  glReadPixels(10, 10, 1, 1, GL_RGBA, GL_UNSIGNED_BYTE, px);
  EXPECT_NEAR(px[0], 51, 1);
  EXPECT_NEAR(px[1], 102, 1);
  EXPECT_NEAR(px[2], 153, 1);
  win.swap_buffers();
  win.poll_events();
  EXPECT_FALSE(win.should_close());
}

}  // namespace
}  // namespace lucent
