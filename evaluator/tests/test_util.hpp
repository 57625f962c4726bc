// Tiny test macros for the ncsg C++ unit tests.
#pragma once
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

struct TestCase {
  const char* name;
  std::function<void()> fn;
};
inline std::vector<TestCase>& test_registry() {
  static std::vector<TestCase> r;
  return r;
}
inline int& test_failures() {
  static int n = 0;
  return n;
}
struct TestRegistrar {
  TestRegistrar(const char* n, std::function<void()> f) { test_registry().push_back({n, f}); }
};
#define TEST(name)                                          \
  static void test_##name();                                \
  static TestRegistrar reg_##name(#name, test_##name);      \
  static void test_##name()
#define CHECK(cond)                                                                   \
  do {                                                                                \
    if (!(cond)) {                                                                    \
      std::fprintf(stderr, "  %s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond); \
      ++test_failures();                                                              \
    }                                                                                 \
  } while (0)
#define CHECK_EQ(a, b)                                                                         \
  do {                                                                                         \
    auto va = (a);                                                                             \
    auto vb = (b);                                                                             \
    if (!(va == vb)) {                                                                         \
      std::fprintf(stderr, "  %s:%d: CHECK_EQ failed: %s == %s (%lld vs %lld)\n", __FILE__,   \
                   __LINE__, #a, #b, (long long)va, (long long)vb);                            \
      ++test_failures();                                                                       \
    }                                                                                          \
  } while (0)
#define CHECK_THROWS(stmt)                                                                 \
  do {                                                                                     \
    bool threw = false;                                                                    \
    try {                                                                                  \
      stmt;                                                                                \
    } catch (...) {                                                                        \
      threw = true;                                                                        \
    }                                                                                      \
    if (!threw) {                                                                          \
      std::fprintf(stderr, "  %s:%d: expected an exception: %s\n", __FILE__, __LINE__, #stmt); \
      ++test_failures();                                                                   \
    }                                                                                      \
  } while (0)

// A small deterministic generator (xorshift64) of doubles in [0, 1): the tests' random scenes.
struct Rng {
  uint64_t x;
  explicit Rng(uint64_t seed = 88172645463325252ull) : x(seed) {}
  double operator()() {
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    return static_cast<double>(x >> 11) / 9007199254740992.0;
  }
};

inline int run_all_tests() {
  for (auto& t : test_registry()) {
    int before = test_failures();
    t.fn();
    std::printf("%s %s\n", test_failures() == before ? "ok  " : "FAIL", t.name);
  }
  std::printf("%d failure(s)\n", test_failures());
  return test_failures() == 0 ? 0 : 1;
}
