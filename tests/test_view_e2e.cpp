// End to end: `lucent view` in a real window under Xvfb, driven by xdotool. CTest runs this
// under xvfb-run; the keys go to the window through XTEST, as a person's would.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <thread>

#include "io/image_io.h"
#include "test_support.h"

namespace lucent {
namespace {

using namespace std::chrono_literals;

bool wait_for(const std::filesystem::path& p, std::chrono::seconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (std::filesystem::exists(p)) {
      std::this_thread::sleep_for(200ms);  // the rename is atomic, but let the writer finish
      return true;
    }
    std::this_thread::sleep_for(50ms);
  }
  return false;
}

double mean_of_object(const std::filesystem::path& p) {
  Result<Image> img = read_image(p);
  EXPECT_TRUE(img.ok()) << p;
  if (!img.ok()) return -1;
  double s = 0;
  int n = 0;
  for (int y = 0; y < img->height; ++y)
    for (int x = 0; x < img->width; ++x) {
      const float g = img->at(x, y, 1);
      if (g > 0.0f) {  // background is black
        s += g;
        ++n;
      }
    }
  return n ? s / n : 0.0;
}

int sh(const std::string& cmd) { return std::system(cmd.c_str()); }

TEST(ViewE2E, KeysChangeTheStimulusAsDocumented) {
  if (!std::getenv("DISPLAY")) GTEST_SKIP() << "no DISPLAY (CTest runs this under xvfb-run)";
  test::TempDir dir;
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    execl(LUCENT_BINARY, LUCENT_BINARY, "view", "--lighting", "back", "--mode", "opaque", "--exposure", "-1",
          "--width", "320", "--height", "240", "--screenshot-dir", dir.path().c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // The window, then its keyboard focus (Xvfb has no window manager to give it).
  ASSERT_EQ(sh("timeout 20 xdotool search --sync --onlyvisible --name 'Lucent - default' windowfocus --sync"), 0);
  std::this_thread::sleep_for(500ms);  // focus reaches the client
  auto key = [&](const char* k) { ASSERT_EQ(sh(std::string("xdotool key --delay 120 ") + k), 0); };

  key("p");
  ASSERT_TRUE(wait_for(dir / "view-000.png", 15s));
  key("m");  // opaque -> reversed
  key("p");
  ASSERT_TRUE(wait_for(dir / "view-001.png", 15s));
  key("l");  // back -> directional (from above): less I_front on the visible side, so the reversed object brightens
  key("p");
  ASSERT_TRUE(wait_for(dir / "view-002.png", 15s));
  key("Escape");

  int status = -1;
  for (int i = 0; i < 100; ++i) {
    if (waitpid(pid, &status, WNOHANG) == pid) break;
    std::this_thread::sleep_for(100ms);
    if (i == 99) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      FAIL() << "lucent view did not quit on Escape";
    }
  }
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);

  const double opaque = mean_of_object(dir / "view-000.png");
  const double reversed = mean_of_object(dir / "view-001.png");
  const double reversed_lit = mean_of_object(dir / "view-002.png");
  // Back light: the opaque object sits near its ambient floor; reversing the diffuse term makes
  // it bright (Eq. 3, with I_front under the lamp mirrored to the viewer's side, 30 degrees above
  // the line of sight); the directional light from above lights less of the visible side than
  // that mirrored lamp does, so I_front falls and 1 - I_front rises.
  EXPECT_GT(reversed, opaque + 0.3) << opaque << " -> " << reversed;
  EXPECT_GT(reversed_lit, reversed + 0.02) << reversed << " -> " << reversed_lit;
}

TEST(ViewE2E, LoadsAnotherMeshFromTheWindow) {
  if (!std::getenv("DISPLAY")) GTEST_SKIP() << "no DISPLAY (CTest runs this under xvfb-run)";
  test::TempDir dir;
  test::write_file(dir / "cube.obj",
                   "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n"
                   "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 4 8 7 3\nf 1 5 8 4\nf 2 3 7 6\n");
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    if (!freopen((dir / "out.txt").c_str(), "w", stdout)) _exit(126);
    execl(LUCENT_BINARY, LUCENT_BINARY, "view", "--width", "900", "--height", "700", "--screenshot-dir",
          dir.path().c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  ASSERT_EQ(sh("timeout 20 xdotool search --sync --onlyvisible --name 'Lucent - default' windowfocus --sync"), 0);
  std::this_thread::sleep_for(800ms);
  // The "mesh" field and the "load" button of the panel at the window's top left (ImGui's default
  // font and spacing put them 306 and 352 pixels down). Buttons are held for a while: ImGui 1.86
  // misses a press and release that fall in one frame (slow frames under the sanitizers).
  auto click = [&](int x, int y) {
    return sh("xdotool mousemove " + std::to_string(x) + " " + std::to_string(y) +
              " sleep 0.4 mousedown 1 sleep 0.4 mouseup 1 sleep 0.4");
  };
  ASSERT_EQ(click(120, 306), 0);
  ASSERT_EQ(sh("xdotool type --delay 40 '" + (dir / "cube.obj").string() + "'"), 0);
  ASSERT_EQ(click(30, 352), 0);
  ASSERT_EQ(click(600, 600), 0);  // away from the panel, so that keys reach the viewer
  ASSERT_EQ(sh("xdotool key p"), 0);
  ASSERT_TRUE(wait_for(dir / "view-000.png", 15s));
  ASSERT_EQ(sh("xdotool key Escape"), 0);
  int status = -1;
  for (int i = 0; i < 100 && waitpid(pid, &status, WNOHANG) != pid; ++i) std::this_thread::sleep_for(100ms);
  if (waitpid(pid, &status, WNOHANG) == 0) kill(pid, SIGKILL);
  const std::string out = test::read_file(dir / "out.txt");
  EXPECT_NE(out.find("view: loaded " + (dir / "cube.obj").string()), std::string::npos) << out;
  // A cube framed from above-front: most of the frame's middle is object.
  Result<Image> img = read_image(dir / "view-000.png");
  ASSERT_TRUE(img.ok());
  EXPECT_GT(img->at(450, 350, 1), 0.05f);
}

}  // namespace
}  // namespace lucent
