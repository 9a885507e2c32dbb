#pragma once
// What a fuzz target does on a bad outcome: print it and abort, so that libFuzzer (or the replay
// main of a normal build) reports a crash with the input that caused it.

#include <cstdio>
#include <cstdlib>

namespace rins::fuzz {

/// Aborts with `what` unless `ok`.
inline void check(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "rins fuzz: invariant violated: %s\n", what);
  std::abort();
}

}  // namespace rins::fuzz
