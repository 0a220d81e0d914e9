#include "shells/shell_parameters.h"

#include <cmath>
#include <string>

#include "common/error.h"

namespace shellspline::shells {

ShellParameters resolve_parameters(const ParameterOverrides& overrides, stack::Header& header) {
  ShellParameters parameters;
  const auto pick = [&](const char* name, const std::optional<double>& given, double& value) {
    if (given)
      value = *given;
    else if (const std::optional<double> stored = header.param(name))
      value = *stored;
    if (!std::isfinite(value) || value < 0.0)
      throw Error(ExitCode::usage, std::string("--") + name, "must be a finite value >= 0");
    header.set_param(name, value);
  };
  pick("mu", overrides.mu, parameters.mu);
  pick("lambda", overrides.lambda, parameters.lambda);
  pick("eta", overrides.eta, parameters.eta);
  return parameters;
}

}  // namespace shellspline::shells
