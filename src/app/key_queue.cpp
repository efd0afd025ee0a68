#include "app/key_queue.h"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

namespace lucent::cli {

namespace {
std::vector<int> g_pressed;
void on_key(GLFWwindow*, int key, int, int action, int) {
  if (action == GLFW_PRESS || action == GLFW_REPEAT) g_pressed.push_back(key);
}
}  // namespace

void install_key_queue(GLFWwindow* window) { glfwSetKeyCallback(window, on_key); }

std::vector<int> take_keys() {
  std::vector<int> k;
  k.swap(g_pressed);
  return k;
}

void push_back_keys(const std::vector<int>& keys) { g_pressed.insert(g_pressed.begin(), keys.begin(), keys.end()); }

}  // namespace lucent::cli
