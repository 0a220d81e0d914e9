#pragma once
/// \file
/// Cores that the process's working threads leave idle, for a thread that can split one piece
/// of its work in two (the single-precision solves). A process-wide count, not a pool: the
/// borrower starts its own helper thread. Whether a core is lent changes only the timing, never
/// a result: the work is split the same way either way.

namespace shellspline {

/// Takes one idle core if there is one. \return whether it did; then lend_cores(1) gives it back
bool borrow_idle_core();

/// `count` more (fewer) cores idle: a thread that has run out of work lends its own.
void lend_cores(int count);
void withdraw_cores(int count);

/// For a scope: `count` more cores idle (the spare cores beside the work threads, a thread that
/// waits, or one that has run out of work). Nothing is lent where count <= 0.
class ScopedIdleCores {
 public:
  explicit ScopedIdleCores(int count);
  ~ScopedIdleCores();
  ScopedIdleCores(const ScopedIdleCores&) = delete;
  ScopedIdleCores& operator=(const ScopedIdleCores&) = delete;

 private:
  int count_;
};

}  // namespace shellspline
