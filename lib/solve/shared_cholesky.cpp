#include "solve/shared_cholesky.h"

#include <cholmod.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <numeric>
#include <thread>

#include "common/error.h"
#include "common/huge_pages.h"
#include "common/idle_cores.h"

namespace shellspline::solve {
namespace {

/// A CHOLMOD view of an Eigen lower-triangular compressed column matrix (no copy).
cholmod_sparse cholmod_view(const Eigen::SparseMatrix<double>& matrix) {
  if (!matrix.isCompressed())
    throw Error(ExitCode::other, "sparse Cholesky", "the matrix is not in compressed form");
  cholmod_sparse view;
  std::memset(&view, 0, sizeof view);
  view.nrow = static_cast<std::size_t>(matrix.rows());
  view.ncol = static_cast<std::size_t>(matrix.cols());
  view.nzmax = static_cast<std::size_t>(matrix.nonZeros());
  view.p = const_cast<int*>(matrix.outerIndexPtr());
  view.i = const_cast<int*>(matrix.innerIndexPtr());
  view.x = const_cast<double*>(matrix.valuePtr());
  view.stype = -1;
  view.itype = CHOLMOD_INT;
  view.xtype = CHOLMOD_REAL;
  view.dtype = CHOLMOD_DOUBLE;
  view.sorted = 1;
  view.packed = 1;
  return view;
}

[[noreturn]] void throw_cholmod_failure(const char* what, const cholmod_common& common) {
  if (common.status == CHOLMOD_OUT_OF_MEMORY) throw std::bad_alloc();
  throw Error(ExitCode::other, "sparse Cholesky",
              std::string(what) + " failed (CHOLMOD status " + std::to_string(common.status) + ")");
}

/// Routes CHOLMOD's allocations (process-wide) through allocate_large, so that its large
/// factors land on huge pages. Blocks from either allocator are freed by std::free, so blocks
/// allocated before the switch stay valid.
void route_cholmod_allocations() {
  static const bool routed = [] {
    SuiteSparse_config.malloc_func = allocate_large;
    SuiteSparse_config.calloc_func = allocate_large_zeroed;
    return true;
  }();
  static_cast<void>(routed);
}

}  // namespace

struct CholmodWorkspace::Impl {
  cholmod_common common;
  cholmod_dense* solution = nullptr;
  cholmod_dense* y = nullptr;
  cholmod_dense* e = nullptr;

  Impl() {
    route_cholmod_allocations();
    cholmod_start(&common);
    common.supernodal = CHOLMOD_SUPERNODAL;
    common.quick_return_if_not_posdef = 1;
    common.print = 0;  // failures become exceptions or return values, never printed
  }
  ~Impl() {
    cholmod_free_dense(&solution, &common);
    cholmod_free_dense(&y, &common);
    cholmod_free_dense(&e, &common);
    cholmod_finish(&common);
  }
};

CholmodWorkspace::CholmodWorkspace() : impl_(std::make_unique<Impl>()) {}
CholmodWorkspace::~CholmodWorkspace() = default;

struct CholeskyAnalysis::Impl {
  cholmod_factor* symbolic = nullptr;
  cholmod_common* owner = nullptr;  // for freeing; CHOLMOD's allocator is process-wide
  double nonzeros = 0.0;
  double flops = 0.0;
};

CholeskyAnalysis::CholeskyAnalysis(const Eigen::SparseMatrix<double>& lower, int block_size,
                                   CholmodWorkspace& workspace)
    : impl_(std::make_unique<Impl>()) {
  cholmod_common& common = workspace.impl_->common;
  cholmod_sparse matrix = cholmod_view(lower);
  const int saved_methods = common.nmethods;
  const int saved_ordering = common.method[0].ordering;
  if (block_size <= 1) {
    impl_->symbolic = cholmod_analyze(&matrix, &common);
  } else {
    // Step 1: the pattern of the groups (lower triangle), ordered by CHOLMOD's default choice.
    const int groups = static_cast<int>(lower.cols()) / block_size;
    std::vector<std::vector<int>> rows(static_cast<std::size_t>(groups));
    for (int column = 0; column < lower.outerSize(); ++column)
      for (Eigen::SparseMatrix<double>::InnerIterator it(lower, column); it; ++it)
        rows[static_cast<std::size_t>(column / block_size)].push_back(static_cast<int>(it.row()) /
                                                                      block_size);
    std::vector<int> column_starts{0}, row_indices;
    for (std::vector<int>& list : rows) {
      std::sort(list.begin(), list.end());
      list.erase(std::unique(list.begin(), list.end()), list.end());
      row_indices.insert(row_indices.end(), list.begin(), list.end());
      column_starts.push_back(static_cast<int>(row_indices.size()));
    }
    cholmod_sparse graph;
    std::memset(&graph, 0, sizeof graph);
    graph.nrow = graph.ncol = static_cast<std::size_t>(groups);
    graph.nzmax = row_indices.size();
    graph.p = column_starts.data();
    graph.i = row_indices.data();
    graph.stype = -1;
    graph.itype = CHOLMOD_INT;
    graph.xtype = CHOLMOD_PATTERN;
    graph.dtype = CHOLMOD_DOUBLE;
    graph.sorted = 1;
    graph.packed = 1;
    // Minimum degree first; where it fills in much, nested dissection as well, keeping the
    // ordering with fewer flops. (CHOLMOD's own rule, with flops per factor entry scaled to
    // the unknowns: a group entry stands for block_size^2 entries and block_size^3 flops.)
    common.nmethods = 1;
    common.method[0].ordering = CHOLMOD_AMD;
    cholmod_factor* group_factor = cholmod_analyze(&graph, &common);
    if (group_factor && block_size * common.fl / common.lnz >= 500.0 &&
        common.lnz >= 5.0 * static_cast<double>(row_indices.size())) {
      const double amd_flops = common.fl;
      common.method[0].ordering = CHOLMOD_METIS;
      cholmod_factor* dissected = cholmod_analyze(&graph, &common);
      if (dissected && common.fl < amd_flops) std::swap(group_factor, dissected);
      cholmod_free_factor(&dissected, &common);
    }
    if (!group_factor) throw_cholmod_failure("ordering", common);
    // Step 2: expand the group ordering to the unknowns and analyse with it.
    std::vector<int> permutation(static_cast<std::size_t>(lower.cols()));
    const int* group_order = static_cast<const int*>(group_factor->Perm);
    for (int g = 0; g < groups; ++g)
      for (int c = 0; c < block_size; ++c)
        permutation[static_cast<std::size_t>(g * block_size + c)] = group_order[g] * block_size + c;
    cholmod_free_factor(&group_factor, &common);
    common.nmethods = 1;
    common.method[0].ordering = CHOLMOD_GIVEN;
    impl_->symbolic = cholmod_analyze_p(&matrix, permutation.data(), nullptr, 0, &common);
  }
  common.nmethods = saved_methods;
  common.method[0].ordering = saved_ordering;
  if (!impl_->symbolic) throw_cholmod_failure("symbolic analysis", common);
  impl_->owner = &common;
  impl_->nonzeros = common.lnz;
  impl_->flops = common.fl;
}

CholeskyAnalysis::~CholeskyAnalysis() {
  if (impl_ && impl_->symbolic) {
    cholmod_common common;
    cholmod_start(&common);
    cholmod_free_factor(&impl_->symbolic, &common);
    cholmod_finish(&common);
  }
}

double CholeskyAnalysis::factor_nonzeros() const {
  return impl_->nonzeros;
}
double CholeskyAnalysis::factorization_flops() const {
  return impl_->flops;
}

struct CholeskyFactor::Impl {
  cholmod_factor* factor = nullptr;
};

CholeskyFactor::CholeskyFactor(const CholeskyAnalysis& analysis, CholmodWorkspace& workspace)
    : impl_(std::make_unique<Impl>()) {
  impl_->factor = cholmod_copy_factor(analysis.impl_->symbolic, &workspace.impl_->common);
  if (!impl_->factor) throw_cholmod_failure("copying the analysis", workspace.impl_->common);
}

CholeskyFactor::~CholeskyFactor() {
  if (impl_ && impl_->factor) {
    cholmod_common common;
    cholmod_start(&common);
    cholmod_free_factor(&impl_->factor, &common);
    cholmod_finish(&common);
  }
}

bool CholeskyFactor::factorize(const Eigen::SparseMatrix<double>& lower, double shift,
                               CholmodWorkspace& workspace) {
  cholmod_common& common = workspace.impl_->common;
  cholmod_sparse matrix = cholmod_view(lower);
  double beta[2] = {shift, 0.0};
  const int ok = cholmod_factorize_p(&matrix, beta, nullptr, 0, impl_->factor, &common);
  if (common.status == CHOLMOD_OUT_OF_MEMORY) throw std::bad_alloc();
  return ok && common.status == CHOLMOD_OK && impl_->factor->minor == impl_->factor->n;
}

void CholeskyFactor::solve(const Eigen::VectorXd& rhs, Eigen::VectorXd& solution,
                           CholmodWorkspace& workspace) const {
  CholmodWorkspace::Impl& ws = *workspace.impl_;
  cholmod_dense b;
  std::memset(&b, 0, sizeof b);
  b.nrow = b.nzmax = b.d = static_cast<std::size_t>(rhs.size());
  b.ncol = 1;
  b.x = const_cast<double*>(rhs.data());
  b.xtype = CHOLMOD_REAL;
  b.dtype = CHOLMOD_DOUBLE;
  if (!cholmod_solve2(CHOLMOD_A, impl_->factor, &b, nullptr, &ws.solution, nullptr, &ws.y, &ws.e,
                      &ws.common))
    throw_cholmod_failure("solve", ws.common);
  solution.resize(rhs.size());
  std::copy_n(static_cast<const double*>(ws.solution->x), rhs.size(), solution.data());
}

std::size_t CholeskyFactor::bytes() const {
  const cholmod_factor* f = impl_->factor;
  return f->xsize * sizeof(double) + (f->ssize + f->nsuper + 1) * sizeof(int);
}

namespace {

/// Where column j of a packed supernode of `height` rows starts: the columns before it hold
/// height, height - 1, ... entries.
inline std::size_t packed_column_offset(std::size_t j, std::size_t height) {
  return j * height - j * (j - 1) / 2;
}

}  // namespace

namespace {

void require_supernodal(const cholmod_factor& l) {
  if (!l.is_super || !l.is_ll || l.xtype != CHOLMOD_REAL)
    throw Error(ExitCode::other, "sparse Cholesky",
                "a single-precision copy needs a supernodal factor");
}

}  // namespace

SinglePrecisionFactor::SinglePrecisionFactor(const CholeskyFactor& factor,
                                             std::size_t split_minimum) {
  const cholmod_factor& l = *factor.impl_->factor;
  require_supernodal(l);
  copy_structure(l, split_minimum);
  values_.reset(static_cast<float*>(allocate_large(value_count_ * sizeof(float))));
  if (!values_ && value_count_ > 0) throw std::bad_alloc();
  round_values(l, static_cast<const double*>(l.x));
}

SinglePrecisionFactor::SinglePrecisionFactor(std::unique_ptr<CholeskyFactor> factor,
                                             std::size_t split_minimum) {
  cholmod_factor& l = *factor->impl_->factor;
  require_supernodal(l);
  copy_structure(l, split_minimum);
  // Step 1: take the double values from CHOLMOD (allocate_large's block: std::free frees it);
  // the factor is freed without them.
  const std::size_t double_bytes = l.xsize * sizeof(double);
  auto* doubles = static_cast<double*>(l.x);
  l.x = nullptr;
  values_.reset(reinterpret_cast<float*>(doubles));
  // Step 2: round in place. Each packed float lies no further in than the double it comes
  // from, so a column's floats only overwrite doubles already read.
  round_values(l, doubles);
  factor.reset();
  // Step 3: the whole pages behind the floats go back to the system.
  const auto page = static_cast<std::uintptr_t>(sysconf(_SC_PAGESIZE));
  const auto block = reinterpret_cast<std::uintptr_t>(doubles);
  const std::uintptr_t first = (block + value_count_ * sizeof(float) + page - 1) / page * page;
  const std::uintptr_t end = (block + double_bytes) / page * page;
  if (first < end) madvise(reinterpret_cast<void*>(first), end - first, MADV_DONTNEED);
}

void SinglePrecisionFactor::copy_structure(const cholmod_factor& l, std::size_t split_minimum) {
  size_ = l.n;
  const int* perm = static_cast<const int*>(l.Perm);
  permutation_.assign(perm, perm + size_);
  const int* super = static_cast<const int*>(l.super);
  const int* pi = static_cast<const int*>(l.pi);
  const int* s = static_cast<const int*>(l.s);
  first_column_.assign(super, super + l.nsuper + 1);
  row_start_.assign(pi, pi + l.nsuper + 1);
  value_start_.resize(l.nsuper);
  rows_.assign(s, s + l.ssize);
  // Each supernode's columns packed from their diagonal entry down: CHOLMOD's rectangles also
  // hold the unused upper triangles of the diagonal blocks (14% of the cactus factor's
  // entries), which a solve would stream past.
  value_count_ = 0;
  for (std::size_t sn = 0; sn < l.nsuper; ++sn) {
    const auto columns = static_cast<std::size_t>(super[sn + 1] - super[sn]);
    const auto height = static_cast<std::size_t>(pi[sn + 1] - pi[sn]);
    value_start_[sn] = value_count_;
    value_count_ += columns * height - columns * (columns - 1) / 2;
  }
  plan_split(split_minimum);
}

void SinglePrecisionFactor::round_values(const cholmod_factor& l, const double* x) {
  const int* super = static_cast<const int*>(l.super);
  const int* pi = static_cast<const int*>(l.pi);
  const int* px = static_cast<const int*>(l.px);
  // The solves multiply by the reciprocals of the rounded diagonal: a division per column
  // sat on the solves' critical path (9% of their samples on the cactus).
  inverse_diagonal_.resize(size_);
  // Each column is read whole before its floats are written: x may be values_' own memory.
  std::vector<double> column;
  for (std::size_t sn = 0; sn < l.nsuper; ++sn) {
    const auto k1 = static_cast<std::size_t>(super[sn]);
    const auto columns = static_cast<std::size_t>(super[sn + 1]) - k1;
    const auto height = static_cast<std::size_t>(pi[sn + 1] - pi[sn]);
    float* out = values_.get() + value_start_[sn];
    for (std::size_t j = 0; j < columns; ++j) {
      const double* source = x + px[sn] + j * height;
      column.assign(source + j, source + height);
      inverse_diagonal_[k1 + j] = 1.0 / static_cast<double>(static_cast<float>(column[0]));
      for (const double value : column) *out++ = static_cast<float>(value);
    }
  }
}

namespace {

/// sum a_i b_i with eight partial sums in a fixed order: vectorizable without reassociation,
/// and the same result for every instruction set.
inline double dot(const float* a, const double* b, std::size_t n) {
  double partial[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8)
    for (std::size_t lane = 0; lane < 8; ++lane) partial[lane] += a[i + lane] * b[i + lane];
  double tail = 0.0;
  for (; i < n; ++i) tail += a[i] * b[i];
  return ((partial[0] + partial[1]) + (partial[2] + partial[3])) +
         ((partial[4] + partial[5]) + (partial[6] + partial[7])) + tail;
}

/// Requests the cache lines of values[begin, begin + count), clipped to the factor. The solves
/// request each stretch of the factor a block of columns ahead of reading it: thousands of
/// supernodes, each too short a stream for the hardware prefetcher to pick up on its own.
inline void prefetch(const float* values, std::size_t size, std::size_t begin, std::size_t count) {
  const std::size_t end = std::min(size, begin + count);
  for (std::size_t k = begin; k < end; k += 64 / sizeof(float)) __builtin_prefetch(&values[k]);
}

}  // namespace

void SinglePrecisionFactor::plan_split(std::size_t split_minimum) {
  // Step 1: the supernodal elimination tree (a supernode's parent holds its first row below
  // the diagonal block; parents come later) and the entries of every subtree.
  const std::size_t supernodes = first_column_.size() - 1;
  std::vector<int> column_supernode(size_);
  for (std::size_t sn = 0; sn < supernodes; ++sn)
    std::fill(column_supernode.begin() + first_column_[sn],
              column_supernode.begin() + first_column_[sn + 1], static_cast<int>(sn));
  std::vector<int> parent(supernodes, -1);
  std::vector<std::vector<int>> children(supernodes);
  std::vector<double> own(supernodes), subtree(supernodes);
  std::vector<int> roots;
  for (std::size_t sn = 0; sn < supernodes; ++sn) {
    const int columns = first_column_[sn + 1] - first_column_[sn];
    const std::size_t end = sn + 1 < supernodes ? value_start_[sn + 1] : value_count_;
    own[sn] = static_cast<double>(end - value_start_[sn]);
    subtree[sn] += own[sn];
    if (row_start_[sn] + columns < row_start_[sn + 1]) {
      parent[sn] = column_supernode[static_cast<std::size_t>(rows_[row_start_[sn] + columns])];
      children[static_cast<std::size_t>(parent[sn])].push_back(static_cast<int>(sn));
      subtree[static_cast<std::size_t>(parent[sn])] += subtree[sn];
    } else {
      roots.push_back(static_cast<int>(sn));
    }
  }
  // Step 2: move the heaviest subtree root into the shared top until the subtrees below split
  // best into two halves (largest first into the lighter half): the least top + larger half.
  const auto total = static_cast<double>(value_count_);
  std::vector<int> frontier = roots, best_frontier;
  std::vector<int> best_half;
  double top = 0.0, best_time = total;
  for (int expansions = 0; expansions < 4096 && !frontier.empty() && top < best_time;
       ++expansions) {
    std::sort(frontier.begin(), frontier.end(), [&](int a, int b) {
      return subtree[static_cast<std::size_t>(a)] > subtree[static_cast<std::size_t>(b)] ||
             (subtree[static_cast<std::size_t>(a)] == subtree[static_cast<std::size_t>(b)] &&
              a < b);
    });
    double halves[2] = {0.0, 0.0};
    std::vector<int> half(frontier.size());
    for (std::size_t i = 0; i < frontier.size(); ++i) {
      half[i] = halves[1] < halves[0] ? 1 : 0;
      halves[half[i]] += subtree[static_cast<std::size_t>(frontier[i])];
    }
    if (top + std::max(halves[0], halves[1]) < best_time) {
      best_time = top + std::max(halves[0], halves[1]);
      best_frontier = frontier;
      best_half = half;
    }
    const int heaviest = frontier.front();
    frontier.erase(frontier.begin());
    const std::size_t h = static_cast<std::size_t>(heaviest);
    top += own[h];
    frontier.insert(frontier.end(), children[h].begin(), children[h].end());
  }
  // Step 3: worth it only if the two halves run in clearly less time than the whole.
  for (std::vector<int>& half : halves_) half.clear();
  top_.clear();
  if (value_count_ < split_minimum || best_time > 0.8 * total) {
    top_.resize(supernodes);
    std::iota(top_.begin(), top_.end(), 0);
    return;
  }
  constexpr int in_top = 2;
  std::vector<int> label(supernodes, in_top);  // else the half
  for (std::size_t i = 0; i < best_frontier.size(); ++i)
    label[static_cast<std::size_t>(best_frontier[i])] = best_half[i];
  for (std::size_t step = 0; step < supernodes; ++step) {
    const std::size_t sn = supernodes - 1 - step;
    if (label[sn] == in_top && parent[sn] >= 0 &&
        label[static_cast<std::size_t>(parent[sn])] != in_top)
      label[sn] = label[static_cast<std::size_t>(parent[sn])];
  }
  for (std::size_t sn = 0; sn < supernodes; ++sn)
    (label[sn] == in_top ? top_ : halves_[label[sn]]).push_back(static_cast<int>(sn));
}

// The loops below are what limits preconditioned CG: compiled for AVX2/AVX-512 as well as for
// the baseline, picked at run time (GCC/clang function multiversioning).
__attribute__((target_clones("avx512f", "avx2", "default"))) void
SinglePrecisionFactor::forward_substitute(const std::vector<int>& supernodes, double* y,
                                          double* u) const {
  // Supernode by supernode, in a copy u of the supernode's rows (its own unknowns, then zeros
  // for the rows below, scattered at the end). Four columns at a time: their 4 x 4 triangle in
  // registers, then one pass over the rows under it. Every row still subtracts its terms in
  // column order, so the result is the column-by-column one; the blocks save three of every
  // four passes over u and the chain of stores and reloads from one column to the next.
  for (const int supernode : supernodes) {
    const auto sn = static_cast<std::size_t>(supernode);
    const std::size_t k1 = static_cast<std::size_t>(first_column_[sn]);
    const std::size_t columns = static_cast<std::size_t>(first_column_[sn + 1]) - k1;
    const std::size_t height = static_cast<std::size_t>(row_start_[sn + 1] - row_start_[sn]);
    const float* block = values_.get() + value_start_[sn];
    const int* rows = rows_.data() + row_start_[sn] + columns;
    const double* inverse = inverse_diagonal_.data() + k1;
    std::copy(y + k1, y + k1 + columns, u);
    std::fill(u + columns, u + height, 0.0);
    std::size_t j = 0;
    for (; j + 4 <= columns; j += 4) {
      const float* c0 = block + packed_column_offset(j, height);  // [0]: the diagonal
      const float* c1 = c0 + (height - j);
      const float* c2 = c1 + (height - j - 1);
      const float* c3 = c2 + (height - j - 2);
      const double u0 = u[j] * inverse[j];
      const double u1 = (u[j + 1] - c0[1] * u0) * inverse[j + 1];
      const double u2 = ((u[j + 2] - c0[2] * u0) - c1[1] * u1) * inverse[j + 2];
      const double u3 = (((u[j + 3] - c0[3] * u0) - c1[2] * u1) - c2[1] * u2) * inverse[j + 3];
      u[j] = u0;
      u[j + 1] = u1;
      u[j + 2] = u2;
      u[j + 3] = u3;
      double* under = u + j + 4;
      const std::size_t count = height - j - 4;
      prefetch(values_.get(), value_count_,
               static_cast<std::size_t>(c3 - values_.get()) + count + 1,
               4 * count + 16);  // the next four columns
      for (std::size_t i = 0; i < count; ++i)
        under[i] =
            (((under[i] - c0[4 + i] * u0) - c1[3 + i] * u1) - c2[2 + i] * u2) - c3[1 + i] * u3;
    }
    for (; j < columns; ++j) {
      const float* column = block + packed_column_offset(j, height);
      const double uj = u[j] * inverse[j];
      u[j] = uj;
      for (std::size_t i = j + 1; i < height; ++i) u[i] -= column[i - j] * uj;
    }
    std::copy(u, u + columns, y + k1);
    for (std::size_t i = 0; i < height - columns; ++i) y[rows[i]] += u[columns + i];
  }
}

__attribute__((target_clones("avx512f", "avx2", "default"))) void
SinglePrecisionFactor::back_substitute(const std::vector<int>& supernodes, double* y,
                                       double* t) const {
  // Supernodes in reverse: first the rows below, a dot product per column in the order the
  // columns lie in memory (each requests the column two ahead), then the diagonal block four
  // columns at a time from its last: the dot products with the rows solved under the four,
  // then their 4 x 4 triangle in registers.
  for (auto it = supernodes.rbegin(); it != supernodes.rend(); ++it) {
    const auto sn = static_cast<std::size_t>(*it);
    const std::size_t k1 = static_cast<std::size_t>(first_column_[sn]);
    const std::size_t columns = static_cast<std::size_t>(first_column_[sn + 1]) - k1;
    const std::size_t height = static_cast<std::size_t>(row_start_[sn + 1] - row_start_[sn]);
    const std::size_t below = height - columns;
    const float* block = values_.get() + value_start_[sn];
    const int* rows = rows_.data() + row_start_[sn] + columns;
    const double* inverse = inverse_diagonal_.data() + k1;
    double* x = y + k1;
    for (std::size_t i = 0; i < below; ++i) t[i] = y[rows[i]];
    for (std::size_t j = 0; j < columns; ++j) {
      const float* column = block + packed_column_offset(j, height) + (columns - j);
      prefetch(values_.get(), value_count_,
               static_cast<std::size_t>(column - values_.get()) + below + (height - j),
               height - j);  // the column two ahead
      x[j] -= dot(column, t, below);
    }
    std::size_t j = columns;
    for (; j >= 4; j -= 4) {
      const std::size_t first = j - 4;
      const float* c0 = block + packed_column_offset(first, height);
      const float* c1 = c0 + (height - first);
      const float* c2 = c1 + (height - first - 1);
      const float* c3 = c2 + (height - first - 2);
      const double* solved = x + j;
      const std::size_t count = columns - j;
      const double s0 = dot(c0 + 4, solved, count), s1 = dot(c1 + 3, solved, count);
      const double s2 = dot(c2 + 2, solved, count), s3 = dot(c3 + 1, solved, count);
      const double x3 = (x[first + 3] - s3) * inverse[first + 3];
      const double x2 = ((x[first + 2] - s2) - c2[1] * x3) * inverse[first + 2];
      const double x1 = (((x[first + 1] - s1) - c1[1] * x2) - c1[2] * x3) * inverse[first + 1];
      const double x0 =
          ((((x[first] - s0) - c0[1] * x1) - c0[2] * x2) - c0[3] * x3) * inverse[first];
      x[first] = x0;
      x[first + 1] = x1;
      x[first + 2] = x2;
      x[first + 3] = x3;
    }
    while (j > 0) {
      --j;
      const float* column = block + packed_column_offset(j, height);
      x[j] = (x[j] - dot(column + 1, x + j + 1, columns - j - 1)) * inverse[j];
    }
  }
}

namespace {

/// Runs first() here and second() on a borrowed idle core, or both here when none is idle.
template <typename First, typename Second>
void run_both(const First& first, const Second& second) {
  if (!borrow_idle_core()) {
    first();
    second();
    return;
  }
  try {
    std::thread helper(second);
    first();
    helper.join();
  } catch (...) {
    lend_cores(1);
    throw;
  }
  lend_cores(1);
}

}  // namespace

void SinglePrecisionFactor::solve(const Eigen::VectorXd& rhs, Eigen::VectorXd& solution,
                                  std::vector<double>& scratch) const {
  scratch.resize((is_split() ? 4 : 2) * size_);
  double* y = scratch.data();
  double* t = y + size_;
  for (std::size_t k = 0; k < size_; ++k) y[k] = rhs[permutation_[k]];
  if (!is_split()) {
    forward_substitute(top_, y, t);
    back_substitute(top_, y, t);
  } else {
    // Step 1: forward substitution in the two subtrees at once, the second half's updates of
    // the top gathered on their own in y1 and added afterwards (so the sums are grouped the
    // same way whether or not the halves ran in parallel), then in the top.
    double* y1 = t + size_;
    double* t1 = y1 + size_;
    for (const int sn : halves_[1])
      std::copy(y + first_column_[sn], y + first_column_[sn + 1], y1 + first_column_[sn]);
    for (const int sn : top_) std::fill(y1 + first_column_[sn], y1 + first_column_[sn + 1], 0.0);
    run_both([&] { forward_substitute(halves_[0], y, t); },
             [&] { forward_substitute(halves_[1], y1, t1); });
    for (const int sn : halves_[1])
      std::copy(y1 + first_column_[sn], y1 + first_column_[sn + 1], y + first_column_[sn]);
    for (const int sn : top_)
      for (int k = first_column_[sn]; k < first_column_[sn + 1]; ++k) y[k] += y1[k];
    forward_substitute(top_, y, t);
    // Step 2: back substitution in the top, then in the two subtrees at once: each reads only
    // its own unknowns and the top's.
    back_substitute(top_, y, t);
    run_both([&] { back_substitute(halves_[0], y, t); },
             [&] { back_substitute(halves_[1], y, t1); });
  }
  solution.resize(static_cast<Eigen::Index>(size_));
  for (std::size_t k = 0; k < size_; ++k) solution[permutation_[k]] = y[k];
}

std::size_t SinglePrecisionFactor::bytes() const {
  return value_count_ * sizeof(float) + inverse_diagonal_.size() * sizeof(double) +
         (rows_.size() + permutation_.size() + 2 * first_column_.size()) * sizeof(int) +
         value_start_.size() * sizeof(std::size_t) +
         (halves_[0].size() + halves_[1].size() + top_.size()) * sizeof(int);
}

}  // namespace shellspline::solve
