#include "lta/reconstruct_stack.h"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "cl/element_shim.h"
#include "common/clock.h"
#include "common/error.h"
#include "common/parallel.h"
#include "lta/reference.h"
#include "mesh/validate.h"
#include "solve/library_threads.h"
SHELLSPLINE_ELEMENT_HEADER_BEGIN
#include "element_geometry.h"
SHELLSPLINE_ELEMENT_HEADER_END

namespace shellspline::lta {
namespace {

/// The frames one keyframe's task reconstructs: two chains walking away from it.
struct Task {
  std::optional<std::size_t> anchor;   ///< frame index of the keyframe, if any
  std::vector<std::size_t> chains[2];  ///< frames left and right, nearest first
};

/// Groups the frames that need a solve by their nearest keyframe with positions (cyclically
/// for a periodic stack; a tie goes to the earlier keyframe), each group walking outwards.
std::vector<Task> make_tasks(const stack::Header& header, const std::vector<bool>& is_anchor,
                             const std::vector<bool>& needs_solve) {
  const std::size_t n = header.frames.size();
  std::vector<std::size_t> anchors;
  for (std::size_t f = 0; f < n; ++f)
    if (is_anchor[f]) anchors.push_back(f);
  std::vector<Task> tasks(anchors.empty() ? 1 : anchors.size());
  if (anchors.empty()) {
    for (std::size_t f = 0; f < n; ++f)
      if (needs_solve[f]) tasks[0].chains[1].push_back(f);
    return tasks;
  }
  for (std::size_t j = 0; j < anchors.size(); ++j) tasks[j].anchor = anchors[j];
  const std::optional<std::int64_t> period = header.period;
  struct Choice {
    std::size_t task;
    int side;
    std::int64_t distance;
  };
  std::vector<std::vector<std::pair<std::int64_t, std::size_t>>> members[2];
  members[0].resize(anchors.size());
  members[1].resize(anchors.size());
  for (std::size_t f = 0; f < n; ++f) {
    if (!needs_solve[f]) continue;
    std::optional<Choice> best;
    for (std::size_t j = 0; j < anchors.size(); ++j) {
      std::int64_t offset = header.frames[f].time - header.frames[anchors[j]].time;  // > 0: right
      if (period) {
        offset = ((offset % *period) + *period) % *period;
        if (offset > *period - offset) offset -= *period;
      }
      const std::int64_t distance = offset < 0 ? -offset : offset;
      const int side = offset < 0 ? 0 : 1;
      // Ties: prefer the keyframe the frame follows (its right chain), then the earlier one.
      if (!best || distance < best->distance || (distance == best->distance && side > best->side))
        best = Choice{j, side, distance};
    }
    members[best->side][best->task].push_back({best->distance, f});
  }
  for (int side = 0; side < 2; ++side)
    for (std::size_t j = 0; j < anchors.size(); ++j) {
      auto& list = members[side][j];
      std::sort(list.begin(), list.end());
      for (const auto& [distance, f] : list) tasks[j].chains[side].push_back(f);
    }
  return tasks;
}

/// The factorization at a keyframe, made by the first of its chains to start and shared with
/// the other; released by this table once both have taken it (large meshes: one factor less
/// in memory as soon as the chains replace it).
struct AnchorFactor {
  std::mutex mutex;
  std::shared_ptr<const Preconditioner> factor;
  std::size_t chains = 0;  ///< chains that have not taken it yet

  template <class Make>
  std::shared_ptr<const Preconditioner> take(const Make& make) {
    const std::lock_guard<std::mutex> lock(mutex);
    if (!factor) factor = make();
    std::shared_ptr<const Preconditioner> taken = factor;
    if (--chains == 0) factor.reset();
    return taken;
  }
};

/// Counts degenerate faces of `x` and faces whose normal points against the one in `before`.
void check_faces(const mesh::Topology& topology, const std::vector<double>& x,
                 const std::vector<double>& before, FrameOutcome& outcome) {
  for (std::size_t t = 0; t < topology.face_count(); ++t) {
    const auto corner = [&](const std::vector<double>& p, std::size_t q) {
      return element::vload3(topology.faces[3 * t + q], p.data());
    };
    const element::double3 a = corner(x, 0), b = corner(x, 1), c = corner(x, 2);
    const double longest =
        std::max({element::length(b - a), element::length(c - b), element::length(a - c)});
    if (!(element::ss_triangle_area(a, b, c) > mesh::degenerate_area_tolerance * longest * longest))
      ++outcome.degenerate_faces;
    const element::double3 normal = element::cross(b - a, c - a);
    const element::double3 normal_before = element::cross(corner(before, 1) - corner(before, 0),
                                                          corner(before, 2) - corner(before, 0));
    if (element::dot(normal, normal_before) < 0.0) ++outcome.flipped_faces;
  }
}

/// Reads a positions stack with one shell per frame of `header` (init or reference shells).
std::vector<std::vector<double>> read_shells(const std::string& path, const stack::Header& header,
                                             const mesh::Topology& topology, const char* what) {
  stack::Reader reader(path);
  reader.require_kind(stack::Kind::positions);
  const stack::Header& other = reader.header();
  if (other.vertex_count != topology.vertex_count || other.faces != topology.faces)
    throw_bad_input(reader.name(),
                    std::string("the ") + what + " shells' mesh differs from the stack's");
  bool same_times = other.frames.size() == header.frames.size();
  for (std::size_t f = 0; same_times && f < header.frames.size(); ++f)
    same_times = other.frames[f].time == header.frames[f].time;
  if (!same_times)
    throw_bad_input(reader.name(), std::string("the ") + what +
                                       " shells' frame times differ from the stack's (" +
                                       std::to_string(header.frames.size()) + " frames needed)");
  std::vector<std::vector<double>> shells;
  stack::Frame frame;
  while (reader.next(frame)) {
    mesh::check_shell(topology, frame.positions,
                      reader.name() + ": frame " + std::to_string(shells.size()));
    shells.push_back(std::move(frame.positions));
  }
  return shells;
}

/// The weights of the constant reference `record` names, the keyframe at time record.time:
/// from `frames` (the frames of `spline`) when that stack holds it, else from the lta stack
/// `reference_path` (e.g. the unsplit spline), checked against the record's descriptor hash.
/// \throw Error (exit 3) when neither holds it, or it is not the keyframe spline-solve used.
void constant_reference(const stack::Reader& spline, const std::vector<stack::Frame>& frames,
                        const ReferenceRecord& record, const std::string& reference_path,
                        ReferenceWeights& weights) {
  const std::string keyframe = "the keyframe at time " + std::to_string(*record.time);
  stack::Frame other;
  const stack::Frame* reference = nullptr;
  std::string where;
  if (reference_path.empty()) {
    // Step 1a: the stack's own keyframe at that time.
    const std::optional<std::size_t> f = spline.header().frame_at(*record.time);
    if (!f || !spline.header().frames[*f].key)
      throw_bad_input(spline.name(), "its constant reference, " + keyframe +
                                         ", is not in this stack (a piece of a split spline?): "
                                         "pass a stack that holds it with --reference, e.g. the "
                                         "unsplit spline");
    reference = &frames[*f];
    where = spline.name() + ": frame " + std::to_string(*f);
  } else {
    // Step 1b: the frame at that time of another lta stack of the same mesh.
    stack::Reader reader(reference_path);
    if (reader.header().kind != stack::Kind::lta)
      throw_bad_input(reader.name(),
                      "the spline was solved with the constant reference, " + keyframe +
                          ": --reference takes an lta stack that holds it (e.g. the unsplit "
                          "spline or the encoded keyframes), not a " +
                          stack::to_string(reader.header().kind) + " stack");
    if (reader.header().vertex_count != spline.topology().vertex_count ||
        reader.header().faces != spline.topology().faces)
      throw_bad_input(reader.name(), "the reference stack's mesh differs from the spline's");
    const std::optional<std::size_t> f = reader.header().frame_at(*record.time);
    if (!f)
      throw_bad_input(reader.name(), "holds no frame at time " + std::to_string(*record.time) +
                                         " (the spline's constant reference, " + keyframe + ")");
    while (reader.frames_read() <= *f) reader.next(other);
    reference = &other;
    where = reader.name() + ": frame " + std::to_string(*f);
  }
  // Step 2: the same lengths and areas as spline-solve's keyframe, then their weights.
  if (descriptor_hash(reference->lengths, reference->areas) != record.descriptors)
    throw_bad_input(where, "is not the spline's constant reference, " + keyframe +
                               " it was solved with (its lengths and areas differ)");
  reference_weights(spline.topology(), reference->lengths, reference->areas, where, weights);
}

/// Checks the reference shell at `time` (its shell_hash() `hash`) against the record.
/// \throw Error (exit 3) when the record has no shell at that time or another one.
void check_reference_shell(const ReferenceRecord& record, std::int64_t time, std::uint64_t hash,
                           const std::string& spline_name, const std::string& reference_name) {
  const auto found = std::lower_bound(record.shells.begin(), record.shells.end(), time,
                                      [](const std::pair<std::int64_t, std::uint64_t>& shell,
                                         std::int64_t t) { return shell.first < t; });
  if (found == record.shells.end() || found->first != time)
    throw_bad_input(spline_name,
                    "its reference record has no shell at time " + std::to_string(time));
  if (found->second != hash)
    throw_bad_input(reference_name, "is not the reference stack the spline was solved with ('" +
                                        record.name + "'): its shell at time " +
                                        std::to_string(time) + " differs");
}

}  // namespace

ReconstructStackSummary reconstruct_lta_stack(stack::Reader& spline,
                                              const ReconstructStackOptions& options,
                                              OutputStream& output) {
  const auto start = std::chrono::steady_clock::now();
  spline.require_kind(stack::Kind::lta);
  const stack::Header& header = spline.header();
  const mesh::Topology& topology = spline.topology();
  const std::size_t n = header.frames.size();
  if (n == 0) throw_bad_input(spline.name(), "the stack has no frames");

  // Step 1: every frame's targets (and keyframe positions).
  std::vector<stack::Frame> frames(n);
  for (std::size_t f = 0; f < n; ++f) {
    spline.next(frames[f]);
    if (!frames[f].positions.empty())
      mesh::check_shell(topology, frames[f].positions,
                        spline.name() + ": frame " + std::to_string(f));
  }
  stack::Frame end_check;
  spline.next(end_check);

  // Step 2: the reference weights, as spline-solve used them.
  const std::optional<ReferenceRecord> record = read_reference_record(header);
  std::vector<ReferenceWeights> weights;  // one (constant reference) or one per frame
  if (record && record->constant && record->time) {
    weights.resize(1);
    constant_reference(spline, frames, *record, options.reference, weights[0]);
  } else if (options.reference.empty()) {
    if (record && !record->constant)
      throw Error(ExitCode::usage, spline.name(),
                  "was solved with the reference shells of '" + record->name +
                      "': pass them with --reference");
    // A constant reference without its time (splines solved before it was recorded): the
    // first keyframe this stack holds.
    std::size_t reference_frame = 0;
    for (std::size_t f = 0; f < n; ++f)
      if (header.frames[f].key) {
        reference_frame = f;
        break;
      }
    weights.resize(1);
    reference_weights(topology, frames[reference_frame].lengths, frames[reference_frame].areas,
                      spline.name() + ": frame " + std::to_string(reference_frame), weights[0]);
  } else {
    if (record && record->constant)
      throw_bad_input(spline.name(),
                      "was solved with the constant reference (the first keyframe), not with '" +
                          options.reference + "'");
    std::vector<std::int64_t> times;
    for (const stack::FrameTime& frame : header.frames) times.push_back(frame.time);
    ReferenceStack reference(options.reference, topology, times);
    weights.resize(n);
    for (std::size_t f = 0; f < n; ++f) {
      reference.next(weights[f]);
      if (record && !record->shells.empty())
        check_reference_shell(*record, times[f], reference.last_shell_hash(), spline.name(),
                              reference.name());
    }
    if (record && record->shells.empty() && record->fingerprint != reference.fingerprint())
      throw_bad_input(reference.name(), "is not the reference stack the spline was solved with ('" +
                                            record->name + "', fingerprint " + record->fingerprint +
                                            ")");
  }

  // Step 3: initial guesses and the keyframes that anchor the marching.
  std::vector<std::vector<double>> init;
  if (!options.init.empty()) init = read_shells(options.init, header, topology, "init");
  std::vector<bool> is_anchor(n), needs_solve(n);
  for (std::size_t f = 0; f < n; ++f) {
    is_anchor[f] = header.frames[f].key && !frames[f].positions.empty();
    needs_solve[f] = !is_anchor[f];
  }
  // With --init as starts every frame is a problem of its own (no factorization shared along a
  // chain), so that a frame's bits do not depend on which other frames the run holds: any frame
  // ranges reconstructed apart and joined equal one run (issue 5's scale-out). Marching, they
  // do when the ranges hold whole keyframe cells.
  const bool marching = init.empty() || options.init_as_candidate;
  std::vector<Task> tasks;
  if (marching) {
    tasks = make_tasks(header, is_anchor, needs_solve);
  } else {
    for (std::size_t f = 0; f < n; ++f)
      if (needs_solve[f]) tasks.emplace_back().chains[1].push_back(f);
  }
  if (marching)
    for (const Task& task : tasks)
      if (!task.anchor && !(task.chains[0].empty() && task.chains[1].empty()))
        throw_bad_input(spline.name(),
                        init.empty() ? "no keyframe carries positions to start from: pass --init"
                                     : "no keyframe carries positions to march from: the init "
                                       "shells can only be starts (--init-as start)");
  // The unit of work is a chain, so that a keyframe's two chains run in parallel (a stack of
  // three keyframes has four chains). The keyframes with the most frames go first, for the
  // balance of the threads, each with its two chains next to each other, so that the second
  // takes the keyframe's factorization soon after the first made it.
  struct Chain {
    std::size_t task;
    std::vector<std::size_t> frames;
  };
  std::vector<std::size_t> task_order(tasks.size());
  for (std::size_t t = 0; t < tasks.size(); ++t) task_order[t] = t;
  const auto frames_of = [&](std::size_t t) {
    return tasks[t].chains[0].size() + tasks[t].chains[1].size();
  };
  std::stable_sort(task_order.begin(), task_order.end(),
                   [&](std::size_t a, std::size_t b) { return frames_of(a) > frames_of(b); });
  std::vector<Chain> chains;
  std::vector<AnchorFactor> anchor_factors(tasks.size());
  for (const std::size_t t : task_order) {
    std::vector<std::size_t>* sides[2] = {&tasks[t].chains[0], &tasks[t].chains[1]};
    if (sides[0]->size() < sides[1]->size()) std::swap(sides[0], sides[1]);
    for (std::vector<std::size_t>* side : sides)
      if (!side->empty()) {
        chains.push_back({t, std::move(*side)});
        ++anchor_factors[t].chains;
      }
  }

  // Step 4: the shared pattern and its analysis, then the chains in parallel. The BLAS runs on
  // one thread inside each chain, so that results do not depend on the thread count.
  const ReconstructionPattern pattern(topology, header.fixed, true);
  ReconstructStackSummary summary;
  summary.frames.resize(n);
  std::vector<std::vector<double>> results(n);
  for (std::size_t f = 0; f < n; ++f) {
    summary.frames[f].time = header.frames[f].time;
    summary.frames[f].key = header.frames[f].key;
    if (is_anchor[f]) {
      summary.frames[f].copied = true;
      summary.frames[f].report.converged = true;
      results[f] = frames[f].positions;
    }
  }
  const auto targets_of = [&](std::size_t f) {
    FrameTargets targets;
    targets.lengths = &frames[f].lengths;
    targets.angles = &frames[f].angles;
    targets.areas = &frames[f].areas;
    targets.weights = &weights[weights.size() == 1 ? 0 : f];
    return targets;
  };
  // Worker threads take chains in order; each chain's frames depend only on the chain.
  const std::size_t thread_count = std::max<std::size_t>(
      1, std::min<std::size_t>(static_cast<std::size_t>(omp_get_max_threads()), chains.size()));
  summary.threads = thread_count;
  std::atomic<std::size_t> next_chain{0};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  const auto work = [&] {
    try {
      ShellReconstructor worker(pattern, options.solver, opencl::Runtime::instance());
      for (std::size_t k = next_chain++; k < chains.size(); k = next_chain++) {
        const Task& task = tasks[chains[k].task];
        const std::vector<std::size_t>& chain = chains[k].frames;
        std::shared_ptr<const Preconditioner> preconditioner;
        if (task.anchor && options.solver.linear_solver != LinearSolver::direct)
          preconditioner = anchor_factors[chains[k].task].take([&] {
            return worker.make_preconditioner(targets_of(*task.anchor),
                                              frames[*task.anchor].positions);
          });
        for (std::size_t m = 0; m < chain.size(); ++m) {
          const std::size_t f = chain[m];
          FrameOutcome& outcome = summary.frames[f];
          // The initial guess: --init, else the chain's previous results extrapolated (the
          // anchor counts as the chain's result before its first frame) with the order, up to
          // options.extrapolation, whose shell has the lowest energy: extrapolating from a
          // poorly reconstructed frame can make things much worse. A candidate init shell
          // competes with them (and wins ties).
          const std::vector<double> guess = [&] {
            if (!marching) return init[f];
            const auto earlier = [&](std::size_t back) -> const std::vector<double>& {
              return back < m ? results[chain[m - 1 - back]] : frames[*task.anchor].positions;
            };
            std::vector<double> best;
            double best_energy = 0.0;
            const auto consider = [&](std::vector<double> shell, StartShell source) {
              const double energy = worker.energy(targets_of(f), shell);
              if (best.empty() || energy < best_energy) {
                best.swap(shell);
                best_energy = energy;
                outcome.start = source;
              }
            };
            // A shell computed from the chain's results keeps the fixed vertices where they are.
            const auto consider_derived = [&](std::vector<double> shell, StartShell source) {
              for (const std::uint32_t v : pattern.fixed)
                for (std::size_t c = 0; c < 3; ++c) shell[3 * v + c] = earlier(0)[3 * v + c];
              consider(std::move(shell), source);
            };
            if (!init.empty()) consider(init[f], StartShell::init);
            consider(earlier(0), StartShell::previous);
            // The init shell moved by the correction the previous frame needed: where the init
            // shells err smoothly in time (a prolongation's details), that error carries over.
            if (!init.empty() && m > 0) {
              const std::vector<double>& before = init[chain[m - 1]];
              std::vector<double> corrected(init[f].size());
              for (std::size_t i = 0; i < corrected.size(); ++i)
                corrected[i] = init[f][i] + (earlier(0)[i] - before[i]);
              consider_derived(std::move(corrected), StartShell::corrected_init);
            }
            for (std::size_t order = 1; order <= std::min<std::size_t>(m, options.extrapolation);
                 ++order) {
              std::vector<double> extrapolated(earlier(0).size());
              for (std::size_t i = 0; i < extrapolated.size(); ++i)
                extrapolated[i] = order == 1
                                      ? 2.0 * earlier(0)[i] - earlier(1)[i]
                                      : 3.0 * earlier(0)[i] - 3.0 * earlier(1)[i] + earlier(2)[i];
              consider_derived(std::move(extrapolated),
                               order == 1 ? StartShell::linear : StartShell::quadratic);
            }
            return best;
          }();
          std::vector<double> result = guess;
          const FrameSolveReport* previous = m > 0 ? &summary.frames[chain[m - 1]].report : nullptr;
          const bool refresh =
              previous && previous->cg_iterations > options.solver.refresh_budget *
                                                        pattern.factorization_cost_in_solves() *
                                                        previous->iterations;
          outcome.report = worker.solve(targets_of(f), result, preconditioner, refresh);
          check_faces(topology, result, guess, outcome);
          results[f] = std::move(result);
        }
      }
    } catch (...) {
      const std::lock_guard<std::mutex> lock(failure_mutex);
      if (!failure) failure = std::current_exception();
      next_chain = chains.size();
    }
  };
  {
    const solve::ScopedSingleThreadedLibraries serial_libraries;
    std::vector<std::thread> threads;
    for (std::size_t i = 1; i < thread_count; ++i)
      threads.emplace_back([&] {
        run_parallel_for_serially();
        work();
      });
    work();
    for (std::thread& thread : threads) thread.join();
  }
  if (failure) std::rethrow_exception(failure);

  // Step 5: the shells, in stack order.
  stack::Header out_header = header;
  out_header.kind = stack::Kind::positions;
  record_parameters(out_header, options.solver.parameters);
  stack::Writer writer(output, out_header);
  stack::Frame out_frame;
  for (std::size_t f = 0; f < n; ++f) {
    out_frame.positions.swap(results[f]);
    writer.write(out_frame);
  }
  writer.finish();
  summary.seconds = seconds_since(start);
  return summary;
}

}  // namespace shellspline::lta
