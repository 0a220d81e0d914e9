#pragma once
/// \file
/// The discrete-shells deformation energy (paper eq. 9)
///     W[s, t] = mu W_L + lambda W_A + eta W_Theta,
/// every weight (d_e, l_e, a_t) taken from the first argument s; boundary edges have no bending
/// term and d_e = a_t / 3 of their one face. Element terms run in the kernels of
/// kernels/shell_energy.cl or, with the same formulas, on the CPU; they are assembled by
/// colouring (elements of one colour share no vertex), so every entry sums its contributions in
/// a fixed order: the same bits for any thread count and on every run.

#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include "cl/runtime.h"
#include "mesh/topology.h"
#include "shells/deformation_energy.h"
#include "shells/shell_parameters.h"

namespace shellspline::shells {

/// W on shells of one connectivity; the patterns, colouring and device buffers are built once.
class DiscreteShellsEnergy final : public DeformationEnergy {
 public:
  /// \param use_opencl run the element kernels through OpenCL (needs runtime.uses_opencl())
  DiscreteShellsEnergy(const mesh::Topology& topology, const ShellParameters& parameters,
                       opencl::Runtime& runtime, bool use_opencl);
  /// Uses OpenCL exactly when the runtime does.
  DiscreteShellsEnergy(const mesh::Topology& topology, const ShellParameters& parameters,
                       opencl::Runtime& runtime);
  ~DiscreteShellsEnergy() override;
  DiscreteShellsEnergy(const DiscreteShellsEnergy&) = delete;
  DiscreteShellsEnergy& operator=(const DiscreteShellsEnergy&) = delete;

  std::size_t dimension() const override { return 3 * topology_.vertex_count; }
  bool rigid_motion_invariant() const override { return true; }
  const Eigen::SparseMatrix<double>& lower_pattern() const override { return lower_pattern_; }
  const Eigen::SparseMatrix<double>& full_pattern() const override { return full_pattern_; }
  double value(const Eigen::VectorXd& s, const Eigen::VectorXd& t) const override;
  void evaluate(const Eigen::VectorXd& s, const Eigen::VectorXd& t, unsigned parts,
                EnergyEvaluation& out) const override;

  const ShellParameters& parameters() const { return parameters_; }
  const mesh::Topology& topology() const { return topology_; }
  bool uses_opencl() const { return static_cast<bool>(device_); }
  /// Number of colours of the edge and face elements (for diagnostics).
  std::size_t colour_count() const {
    return edge_colour_start_.size() + face_colour_start_.size() - 2;
  }

 private:
  struct Device;
  void evaluate_cpu(const double* s, const double* t, unsigned parts, EnergyEvaluation& out,
                    double* element_values) const;
  void evaluate_opencl(const Eigen::VectorXd& s, const Eigen::VectorXd& t, unsigned parts,
                       EnergyEvaluation& out, double* element_values) const;

  const mesh::Topology& topology_;
  ShellParameters parameters_;
  Eigen::SparseMatrix<double> lower_pattern_;
  Eigen::SparseMatrix<double> full_pattern_;
  std::vector<std::uint32_t> outer_lower_;  ///< 3#V+1 column starts of lower_pattern_
  std::vector<std::uint32_t> outer_full_;   ///< 3#V+1 column starts of full_pattern_
  std::vector<std::uint32_t> edge_rank_lower_, edge_rank_full_;  ///< #E*16 (see ss_scatter_element)
  std::vector<std::uint32_t> face_rank_lower_, face_rank_full_;  ///< #F*16
  std::vector<std::uint32_t> edge_order_;                        ///< edges sorted by colour
  std::vector<std::size_t> edge_colour_start_;  ///< colour c is edge_order_[start[c], start[c+1])
  std::vector<std::uint32_t> face_order_;
  std::vector<std::size_t> face_colour_start_;
  std::unique_ptr<Device> device_;
};

}  // namespace shellspline::shells
