#pragma once
/// \file
/// Reconstruction of one shell from LΘA descriptors (paper, eq. 12): minimise W^[z[x], z~]
/// over the vertex positions x by damped Gauss-Newton, with residuals and Jacobian blocks from
/// kernels/lta_residuals.cl (or the same element functions on the CPU), matrix-free J^T J
/// products, and sparse Cholesky factors that are analysed once and reused across iterations
/// and frames as preconditioners of conjugate gradients (docs/method-choices.md).

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Sparse>

#include "cl/runtime.h"
#include "lta/parameters.h"
#include "lta/reference.h"
#include "mesh/topology.h"
#include "solve/gauss_newton.h"
#include "solve/shared_cholesky.h"

namespace shellspline::lta {

/// How each Gauss-Newton step's damped normal equations are solved.
enum class LinearSolver {
  direct,       ///< a fresh Cholesky factorization of J^T J at every step
  pcg,          ///< CG preconditioned by a factorization made at an earlier shell
  rotated_pcg,  ///< the same, with that factorization rotated vertex by vertex onto the current
                ///< shell (J^T J of a locally rotated shell is the rotated J^T J)
};

/// "direct", "pcg", "rotated-pcg". \throw Error (exit 2) for another word.
LinearSolver parse_linear_solver(const std::string& word);

/// Options of the reconstruction.
struct ReconstructionOptions {
  EnergyParameters parameters;
  /// Converged when a Gauss-Newton step moves no vertex coordinate by more than tolerance
  /// times the diagonal of the initial guess's bounding box.
  double tolerance = 1e-5;
  int max_iterations = 50;  ///< Gauss-Newton steps per frame
  LinearSolver linear_solver = LinearSolver::rotated_pcg;
  double cg_tolerance = 1e-2;  ///< relative residual of each step's CG solve
  /// When to refactorize, in units of c = (flops of a factorization) / (flops of a solve with
  /// it; 63 for the cactus, 175 for the elephant), a count, so that results never depend on
  /// timings: after cg_budget * c CG iterations in one step, and at the start of a frame when
  /// the frame before it on its side of the keyframe needed more than refresh_budget * c per
  /// Gauss-Newton step. (Timed, the elephant's factorization costs fewer solves than c says;
  /// a unit half as large did not pay: docs/benchmarks.md, 21 Dec fourth session.)
  double cg_budget = 1.0 / 3.0;
  double refresh_budget = 0.1;
  /// What a numeric factorization costs in time, in solves with its factor: 25-41 on both the
  /// cactus and the elephant (docs/method-choices.md), where c says 63 and 175. Where the CG
  /// budget of a step (cg_budget * c) exceeds it, a step whose CG with a factorization made at
  /// an earlier step took at least 2/3 of it has the next step refactorize before its solve.
  /// 0: never.
  double factorization_in_solves = 30.0;
  /// Refactorize when some vertex's one-ring differs from the rotated anchor shell's by more
  /// than this (relative): the factorization no longer describes the shell there, and CG
  /// with it can stop early on a step that is far too short.
  double stale_misfit = 0.5;
  bool use_opencl = false;  ///< residual kernels through OpenCL (else the CPU path)
  /// Keep preconditioners in single precision: half the memory and the solve time.
  bool single_precision_preconditioner = true;
};

/// The index structure of one mesh's reconstruction, shared by every frame and thread:
/// free degrees of freedom, which residual touches which vertex, the pattern of J^T J
/// (3x3 blocks of vertex pairs that share a length, angle or area stencil) and its analysis.
struct ReconstructionPattern {
  /// \param fixed vertices held at their initial positions (strictly increasing)
  ReconstructionPattern(const mesh::Topology& topology, const std::vector<std::uint32_t>& fixed,
                        bool analyse);

  const mesh::Topology& topology;
  std::vector<std::uint32_t> fixed;
  std::vector<std::uint32_t> free_vertices;  ///< #free
  std::vector<std::int32_t> free_index;      ///< #V: index among the free vertices, or -1
  std::size_t residual_count = 0;            ///< 2E + F
  std::size_t jacobian_size = 0;             ///< 18E + 9F
  /// Residual r's free vertex entries: dof base (3 x free index) and Jacobian offset.
  std::vector<std::size_t> residual_begin;  ///< #residuals + 1
  std::vector<std::int32_t> entry_dof;
  std::vector<std::size_t> entry_offset;
  /// Per 3-gradient of the Jacobian layout (6E + 3F of them): the dof base of its vertex, or
  /// dof_count() for a fixed vertex and the absent fourth vertex of a boundary edge, so that
  /// products run over fixed-size rows against vectors padded with three zeros.
  std::vector<std::int32_t> gradient_dof;
  /// Blocks (a, b), a >= b, of the lower triangle of J^T J, with their contributions
  /// (Jacobian offsets of the two vertices' gradients) and positions in `lower`.
  std::vector<std::size_t> block_begin;  ///< #blocks + 1
  std::vector<std::size_t> contribution_a, contribution_b;
  std::vector<std::uint32_t> block_row, block_column;
  std::vector<std::size_t> block_position;  ///< #blocks * 3: value index of (first row, column c)
  Eigen::SparseMatrix<double> lower;        ///< pattern of J^T J's lower triangle (free dofs)
  std::unique_ptr<solve::CholeskyAnalysis> analysis;  ///< when `analyse`
  bool factorizations_are_large() const;
  /// Flops of a numeric factorization over those of one solve with the factor.
  double factorization_cost_in_solves() const;

  std::size_t dof_count() const { return 3 * free_vertices.size(); }
};

/// Targets and weights of one frame.
struct FrameTargets {
  const std::vector<double>* lengths = nullptr;  ///< #E, <= 0: no target
  const std::vector<double>* angles = nullptr;   ///< #E
  const std::vector<double>* areas = nullptr;    ///< #F, <= 0: no target
  const ReferenceWeights* weights = nullptr;     ///< the frame's reference weights
};

/// What one frame's solve did.
struct FrameSolveReport {
  int iterations = 0;      ///< Gauss-Newton steps
  int cg_iterations = 0;   ///< preconditioner applications, all steps
  int factorizations = 0;  ///< numeric Cholesky factorizations
  double initial_energy = 0.0;
  double final_energy = 0.0;
  bool converged = false;
  double seconds = 0.0;
};

/// One tried Gauss-Newton step of a frame, for ShellReconstructor::trace_steps().
struct ReconstructionStep {
  solve::GaussNewtonStep step;
  int cg_iterations = 0;   ///< preconditioner applications of this step
  int factorizations = 0;  ///< numeric factorizations it made
  double seconds = 0.0;    ///< since the step before (or the start of the frame)
};

/// A factorization of J^T J + shift I at an anchor shell, reusable as a preconditioner by any
/// thread (read-only).
struct Preconditioner;

/// Reconstructs shells of one mesh, one at a time; make one per thread.
class ShellReconstructor {
 public:
  ShellReconstructor(const ReconstructionPattern& pattern, const ReconstructionOptions& options,
                     opencl::Runtime& runtime);
  ~ShellReconstructor();
  ShellReconstructor(const ShellReconstructor&) = delete;
  ShellReconstructor& operator=(const ShellReconstructor&) = delete;

  /// A preconditioner made at `anchor` (#V*3) for `targets`.
  std::shared_ptr<const Preconditioner> make_preconditioner(const FrameTargets& targets,
                                                            const std::vector<double>& anchor);

  /// Minimises eq. 12 for `targets` from `positions` (#V*3, updated in place). Fixed vertices
  /// keep their positions; without any, the result is moved rigidly onto the initial guess
  /// (zeroth and first moments). Uses `preconditioner` when the linear solver is CG-based and
  /// replaces it when it had to refactorize (the new one fits the shells that follow);
  /// `refresh_preconditioner` refactorizes at the first step.
  FrameSolveReport solve(const FrameTargets& targets, std::vector<double>& positions,
                         std::shared_ptr<const Preconditioner>& preconditioner,
                         bool refresh_preconditioner = false);

  /// Calls `trace` after every tried step of the following solves (empty: no more calls).
  void trace_steps(std::function<void(const ReconstructionStep&)> trace);

  /// W^ at `positions` for `targets` (infinity where it is undefined).
  double energy(const FrameTargets& targets, const std::vector<double>& positions);

  /// The residuals and Jacobian blocks at `positions` (layout of kernels/lta_residuals.h), for
  /// tests. \param jacobian left empty when not wanted
  void evaluate(const FrameTargets& targets, const std::vector<double>& positions,
                std::vector<double>& residuals, std::vector<double>* jacobian);

  /// The lower triangle of J^T J over the free coordinates at `positions` (pattern.lower's
  /// pattern), for tests and benchmarks.
  Eigen::SparseMatrix<double> normal_matrix(const FrameTargets& targets,
                                            const std::vector<double>& positions);

  /// y = J^T J v at the last evaluate() or normal_matrix() shell (matrix-free), for tests and
  /// benchmarks.
  void normal_product(const Eigen::VectorXd& v, Eigen::VectorXd& y);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace shellspline::lta
