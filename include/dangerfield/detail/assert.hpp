// DANGERFIELD_ASSERT(cond, what): a documented precondition (sizes, data made
// for this model), checked in debug builds (NDEBUG unset) and compiled out in
// release builds, as pinocchio's PINOCCHIO_CHECK_INPUT_ARGUMENT. A failed check
// prints the condition, what it means and where, then aborts: it is a bug in
// the caller, not an input to recover from (inputs are checked and return a
// status in every build).
#pragma once

#include <cstdio>
#include <cstdlib>

#ifdef NDEBUG
#define DANGERFIELD_ASSERT(cond, what) ((void)0)
#else
#define DANGERFIELD_ASSERT(cond, what) \
  ((cond) ? (void)0 : ::dangerfield::detail::assert_fail(#cond, what, __FILE__, __LINE__, __func__))
#endif

namespace dangerfield::detail {

[[noreturn]] inline void assert_fail(const char* cond, const char* what, const char* file, int line,
                                     const char* func) noexcept {
  std::fprintf(stderr, "%s:%d: %s: precondition failed: %s (%s)\n", file, line, func, what, cond);
  std::abort();
}

}  // namespace dangerfield::detail
