// The pass/fail counting of the C++ unit tests in tests/unit: check() counts a check and prints it
// when it fails (every check with g_verbose); check_summary() prints "N passed, M failed" (the line
// the pytest wrappers read) and gives the exit code.
#pragma once
#include <cstdio>

static int g_pass = 0, g_fail = 0;
static bool g_verbose = false;

static void check(bool ok, const char* what, double value = 0.0, double limit = 0.0) {
  if (ok) {
    ++g_pass;
  } else {
    ++g_fail;
  }
  if (!ok || g_verbose) std::printf("%s: %s (value %.3e, limit %.3e)\n", ok ? "ok" : "FAIL", what, value, limit);
}

static int check_summary() {
  std::printf("%d passed, %d failed\n", g_pass, g_fail);
  return g_fail == 0 ? 0 : 1;
}
