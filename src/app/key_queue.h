// Key presses queued by a GLFW callback rather than polled from ImGui's key state: a press and
// release that both land between two frames (a fast typist, xdotool, a slow first frame while
// shaders compile) would otherwise be lost. Install before ImGui, which chains to it.
#pragma once

#include <vector>

struct GLFWwindow;

namespace lucent::cli {

void install_key_queue(GLFWwindow* window);
// The keys pressed (GLFW key codes, with repeats) since the last call.
std::vector<int> take_keys();
// Puts keys back at the front, to be handled next frame.
void push_back_keys(const std::vector<int>& keys);

}  // namespace lucent::cli
