// Bugs, not bad input: a failed LUCENT_CHECK prints both operands and aborts. Input errors are
// returned as lucent::Error (result.h) instead.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <utility>

namespace lucent::detail {
[[noreturn]] inline void check_failed(const char* file, int line, const std::string& what) {
  std::fprintf(stderr, "%s:%d: internal error (a bug in Lucent): %s\n", file, line, what.c_str());
  std::abort();
}
template <class A, class B>
std::string describe(const char* expr, const A& a, const B& b) {
  std::ostringstream s;
  s << expr << " with " << a << " and " << b;
  return s.str();
}
template <class R>
auto checked_value(R&& r, const char* file, int line, const char* expr) {
  if (!r) check_failed(file, line, std::string(expr) + " failed: " + r.error().message);
  return std::move(r).value();
}
}  // namespace lucent::detail

#define LUCENT_CHECK(cond) \
  ((cond) ? (void)0 : ::lucent::detail::check_failed(__FILE__, __LINE__, "CHECK(" #cond ") failed"))

#define LUCENT_CHECK_OP(a, op, b)                                                       \
  do {                                                                                  \
    const auto& lucent_a_ = (a);                                                        \
    const auto& lucent_b_ = (b);                                                        \
    if (!(lucent_a_ op lucent_b_))                                                      \
      ::lucent::detail::check_failed(                                                   \
          __FILE__, __LINE__,                                                           \
          ::lucent::detail::describe("CHECK(" #a " " #op " " #b ") failed", lucent_a_, lucent_b_)); \
  } while (0)

// The value of a Result whose input was validated before (a preset name taken from the table, a
// list already checked): a failure here is a bug, reported as one, never a bad_variant_access.
#define LUCENT_VALUE(expr) ::lucent::detail::checked_value((expr), __FILE__, __LINE__, #expr)

#define LUCENT_CHECK_EQ(a, b) LUCENT_CHECK_OP(a, ==, b)
#define LUCENT_CHECK_LT(a, b) LUCENT_CHECK_OP(a, <, b)
#define LUCENT_CHECK_LE(a, b) LUCENT_CHECK_OP(a, <=, b)
