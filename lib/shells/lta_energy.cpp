#include "shells/lta_energy.h"

#include "common/error.h"

namespace shellspline::shells {

LtaWeights lta_weights(const mesh::Topology& topology, const Descriptors& reference,
                       const ShellParameters& parameters) {
  const std::size_t edge_count = topology.edge_count();
  const std::size_t face_count = topology.face_count();
  LtaWeights weights;
  weights.length.resize(edge_count);
  weights.angle.resize(edge_count);
  weights.area.resize(face_count);
  for (std::size_t f = 0; f < face_count; ++f) {
    if (!(reference.areas[f] > 0.0))
      throw_bad_input("LΘA reference", "face " + std::to_string(f) + " has no positive area");
    weights.area[f] = parameters.lambda / reference.areas[f];
  }
  for (std::size_t e = 0; e < edge_count; ++e) {
    const double l = reference.lengths[e];
    if (!(l > 0.0))
      throw_bad_input("LΘA reference", "edge " + std::to_string(e) + " has no positive length");
    const std::uint32_t f1 = topology.edge_faces[2 * e], f2 = topology.edge_faces[2 * e + 1];
    const double d =
        (reference.areas[f1] + (f2 == mesh::no_index ? 0.0 : reference.areas[f2])) / 3.0;
    weights.length[e] = parameters.mu * d / (l * l);
    weights.angle[e] = f2 == mesh::no_index ? 0.0 : parameters.eta * l * l / d;
  }
  return weights;
}

double lta_energy(const LtaWeights& weights, const Descriptors& z, const Descriptors& z_tilde) {
  double sum = 0.0;
  for (std::size_t e = 0; e < weights.length.size(); ++e) {
    const double dl = z.lengths[e] - z_tilde.lengths[e];
    const double dtheta = z.angles[e] - z_tilde.angles[e];
    sum += weights.length[e] * dl * dl + weights.angle[e] * dtheta * dtheta;
  }
  for (std::size_t f = 0; f < weights.area.size(); ++f) {
    const double da = z.areas[f] - z_tilde.areas[f];
    sum += weights.area[f] * da * da;
  }
  return sum;
}

}  // namespace shellspline::shells
