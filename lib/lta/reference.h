#pragma once
/// \file
/// Reference shells of the LΘA energy (paper, eq. 10): the per-descriptor weights one
/// reference shell gives, the `lta-reference` header record that tells lta-reconstruct which
/// reference spline-solve used, and a reader for a stack of per-frame reference shells.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "mesh/topology.h"
#include "shells/descriptors.h"
#include "stack/frame_stack.h"

namespace shellspline::lta {

/// The weights of the LΘA energy from one reference shell, before mu, lambda and eta:
/// W^ = mu sum_e lengths_e (l_e - l~_e)^2 + lambda sum_t areas_t (a_t - a~_t)^2
///    + eta sum_e angles_e (theta_e - theta~_e)^2.
struct ReferenceWeights {
  std::vector<double> lengths;  ///< #E: d^_e / l^_e^2
  std::vector<double> angles;   ///< #E: l^_e^2 / d^_e, 0 on boundary edges
  std::vector<double> areas;    ///< #F: 1 / a^_t
};

/// Weights from a reference shell's edge lengths and triangle areas; the area measure of an
/// edge is d^_e = (a^_t1 + a^_t2) / 3 (a^_t1 / 3 on the boundary).
/// \param lengths #E, all positive;  \param areas #F, all positive
/// \throw Error (exit 3) naming `where` when a length or area is not positive.
void reference_weights(const mesh::Topology& topology, const std::vector<double>& lengths,
                       const std::vector<double>& areas, const std::string& where,
                       ReferenceWeights& out);

/// Which reference shells a spline was solved with (header lines `lta-reference` and
/// `lta-reference-frames`, see docs/frame-stack.md).
struct ReferenceRecord {
  bool constant = true;  ///< one reference shell, a keyframe (`lta-reference first ...`)
  /// Constant: the time of the reference keyframe and the descriptor_hash() of its lengths
  /// and areas; absent in the old bare `first` form (the first keyframe of the stack read).
  std::optional<std::int64_t> time;
  std::uint64_t descriptors = 0;
  std::string fingerprint;  ///< else: fingerprint of the whole reference stack, 16 hex digits
  std::string name;         ///< and its name when the spline was solved (for messages)
  /// Per-frame: the shell_hash() of every reference shell, by time, in increasing time
  /// (`lta-reference-frames`); empty for splines written before it was recorded.
  std::vector<std::pair<std::int64_t, std::uint64_t>> shells;
};

/// The header keys.
inline constexpr const char* reference_record_key = "lta-reference";
inline constexpr const char* reference_frames_key = "lta-reference-frames";

/// XXH3-64 of the bytes of a reference keyframe's lengths, then its areas (f64, as stored).
std::uint64_t descriptor_hash(const std::vector<double>& lengths, const std::vector<double>& areas);
/// XXH3-64 of the bytes of a reference shell's positions (f64, as stored): unlike a frame
/// checksum it does not depend on the frame's index, so it holds in any selection of frames.
std::uint64_t shell_hash(const std::vector<double>& positions);

/// The record in `header`, if there is one. \throw Error (exit 3) when it is malformed.
std::optional<ReferenceRecord> read_reference_record(const stack::Header& header);
/// Replaces (or adds) the record in `header`, its `lta-reference-frames` lines included.
void write_reference_record(stack::Header& header, const ReferenceRecord& record);

/// Reads a positions stack as the reference shells of a spline, one frame per grid time.
class ReferenceStack {
 public:
  /// Opens `path` and checks it against the spline: same mesh as `topology`, frame times
  /// exactly `times`. \throw Error (exit 3) naming the first mismatch.
  ReferenceStack(const std::string& path, const mesh::Topology& topology,
                 const std::vector<std::int64_t>& times);
  ~ReferenceStack();
  ReferenceStack(const ReferenceStack&) = delete;
  ReferenceStack& operator=(const ReferenceStack&) = delete;

  const std::string& name() const;

  /// Reads the next reference shell and its weights (and its positions, when asked).
  /// \throw Error (exit 3) when the shell is invalid or the stack ends early.
  void next(ReferenceWeights& weights, std::vector<double>* positions = nullptr);
  /// The shell_hash() of the shell next() read last.
  std::uint64_t last_shell_hash() const;
  /// The fingerprint of every frame read; after the last frame, the stack's.
  std::string fingerprint() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace shellspline::lta
