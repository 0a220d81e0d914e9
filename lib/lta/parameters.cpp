#include "lta/parameters.h"

#include <cmath>
#include <string>

#include "common/error.h"

namespace shellspline::lta {
namespace {

double resolve(const stack::Header& header, const char* name, std::optional<double> option,
               double fallback) {
  const double value = option ? *option : header.param(name).value_or(fallback);
  if (!std::isfinite(value) || value < 0.0)
    throw Error(ExitCode::usage, std::string("--") + name,
                "must be a finite number >= 0 (got " + std::to_string(value) + ")");
  return value;
}

}  // namespace

EnergyParameters resolve_parameters(const stack::Header& header, std::optional<double> mu,
                                    std::optional<double> lambda, std::optional<double> eta) {
  const EnergyParameters defaults;
  EnergyParameters parameters;
  parameters.mu = resolve(header, "mu", mu, defaults.mu);
  parameters.lambda = resolve(header, "lambda", lambda, defaults.lambda);
  parameters.eta = resolve(header, "eta", eta, defaults.eta);
  if (parameters.mu == 0.0 && parameters.lambda == 0.0 && parameters.eta == 0.0)
    throw Error(ExitCode::usage, "--mu/--lambda/--eta", "at least one must be positive");
  return parameters;
}

void record_parameters(stack::Header& header, const EnergyParameters& parameters) {
  header.set_param("mu", parameters.mu);
  header.set_param("lambda", parameters.lambda);
  header.set_param("eta", parameters.eta);
}

}  // namespace shellspline::lta
