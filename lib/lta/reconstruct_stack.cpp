#include "lta/reconstruct_stack.h"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "cl/element_shim.h"
#include "common/clock.h"
#include "common/error.h"
#include "common/idle_cores.h"
#include "common/parallel.h"
#include "lta/reference.h"
#include "mesh/validate.h"
#include "solve/library_threads.h"
SHELLSPLINE_ELEMENT_HEADER_BEGIN
#include "element_geometry.h"
SHELLSPLINE_ELEMENT_HEADER_END

namespace shellspline::lta {
namespace {

/// The frames on one side of a keyframe that its task reconstructs, in the order they are
/// solved: by distance from the keyframe. The two sides of a keyframe are tasks of their own so
/// that threads balance over twice as many tasks (three keyframes on two threads left one thread
/// idle for a quarter of the elephant's fine level); they share the keyframe's factorization.
/// A left side also starts from the right side's frames up to its own distance from the
/// keyframe (waiting for them), so that the first frames to the left extrapolate through the
/// keyframe as the spline runs (without them cactus K = 170 took 4% more steps).
struct Task {
  std::optional<std::size_t> anchor;      ///< frame index of the keyframe, if any
  std::optional<std::size_t> right_side;  ///< for a left side: the task of the right side
  struct Member {
    std::size_t frame;
    std::int64_t offset;  ///< time from the keyframe (< 0: left; cyclic for a periodic stack)
  };
  std::vector<Member> members;
};

/// Groups the frames that need a solve by their nearest keyframe with positions (cyclically
/// for a periodic stack; a tie goes to the earlier keyframe) and by their side of it, each group
/// ordered as Task says, in the order the threads take them: the keyframes with the most frames
/// first, for the balance of the threads, a keyframe's left side one task after its right side,
/// so that it seldom waits for it and the keyframe's factorization is soon released. A thread
/// that takes a left side finds its right side taken already: no deadlock. Without such
/// keyframes, one task without an anchor holds them all.
std::vector<Task> make_tasks(const stack::Header& header, const std::vector<bool>& is_anchor,
                             const std::vector<bool>& needs_solve) {
  const std::size_t n = header.frames.size();
  std::vector<std::size_t> anchors;
  for (std::size_t f = 0; f < n; ++f)
    if (is_anchor[f]) anchors.push_back(f);
  // Step 1: task 2j holds the right side of anchor j, task 2j + 1 its left side.
  std::vector<Task> sides(std::max<std::size_t>(1, 2 * anchors.size()));
  for (std::size_t j = 0; j < anchors.size(); ++j)
    sides[2 * j].anchor = sides[2 * j + 1].anchor = anchors[j];
  const std::optional<std::int64_t> period = header.period;
  for (std::size_t f = 0; f < n; ++f) {
    if (!needs_solve[f]) continue;
    std::size_t best = 0;
    std::optional<std::int64_t> best_offset;
    for (std::size_t j = 0; j < anchors.size(); ++j) {
      std::int64_t offset = header.frames[f].time - header.frames[anchors[j]].time;  // > 0: right
      if (period) {
        offset = ((offset % *period) + *period) % *period;
        if (offset > *period - offset) offset -= *period;
      }
      // Ties: prefer the keyframe the frame follows (its right side), then the earlier one.
      if (!best_offset || std::abs(offset) < std::abs(*best_offset) ||
          (std::abs(offset) == std::abs(*best_offset) && offset > 0 && *best_offset < 0)) {
        best = j;
        best_offset = offset;
      }
    }
    const std::int64_t offset = best_offset.value_or(0);
    sides[anchors.empty() ? 0 : 2 * best + (offset < 0 ? 1 : 0)].members.push_back({f, offset});
  }
  // Step 2: each side by distance; the keyframes by their number of frames.
  for (Task& side : sides)
    std::stable_sort(side.members.begin(), side.members.end(),
                     [](const Task::Member& a, const Task::Member& b) {
                       return std::abs(a.offset) < std::abs(b.offset);
                     });
  if (anchors.empty()) return sides;
  std::vector<std::size_t> keyframes(anchors.size());
  for (std::size_t j = 0; j < keyframes.size(); ++j) keyframes[j] = j;
  const auto frames_of = [&](std::size_t j) {
    return sides[2 * j].members.size() + sides[2 * j + 1].members.size();
  };
  std::stable_sort(keyframes.begin(), keyframes.end(),
                   [&](std::size_t a, std::size_t b) { return frames_of(a) > frames_of(b); });
  // Step 3: the sides that hold frames in the order above, a left side linked to its right side.
  std::vector<Task> tasks;
  std::optional<std::size_t> previous_right;  // the last keyframe's right side, if it had one
  for (std::size_t i = 0; i <= keyframes.size(); ++i) {
    std::optional<std::size_t> right;
    if (i < keyframes.size() && !sides[2 * keyframes[i]].members.empty()) {
      right = tasks.size();
      tasks.push_back(std::move(sides[2 * keyframes[i]]));
    }
    if (i > 0 && !sides[2 * keyframes[i - 1] + 1].members.empty()) {
      tasks.push_back(std::move(sides[2 * keyframes[i - 1] + 1]));
      tasks.back().right_side = previous_right;
    }
    previous_right = right;
  }
  return tasks;
}

/// A keyframe's factorization, made by the first of its two tasks that needs it and released
/// once both have taken it (the elephant's single-precision factor is 0.6 GB).
class KeyframePreconditioner {
 public:
  explicit KeyframePreconditioner(std::size_t users) : users_(users) {}

  /// The factorization, made with `make` when this is the first call.
  template <typename Make>
  std::shared_ptr<const Preconditioner> take(Make&& make) {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (!made_) {
      preconditioner_ = make();
      made_ = true;
    }
    std::shared_ptr<const Preconditioner> taken = preconditioner_;
    if (--users_ == 0) preconditioner_.reset();
    return taken;
  }

 private:
  std::mutex mutex_;
  std::size_t users_;
  bool made_ = false;
  std::shared_ptr<const Preconditioner> preconditioner_;
};

/// Lagrange weights at `at` of the polynomial through values at `nodes` (distinct).
std::vector<double> lagrange_weights(const std::vector<std::int64_t>& nodes, std::int64_t at) {
  std::vector<double> weights(nodes.size(), 1.0);
  for (std::size_t i = 0; i < nodes.size(); ++i)
    for (std::size_t j = 0; j < nodes.size(); ++j)
      if (j != i)
        weights[i] *= static_cast<double>(at - nodes[j]) / static_cast<double>(nodes[i] - nodes[j]);
  return weights;
}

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
  // With --init as starts every frame is a problem of its own (no factorization shared with
  // other frames), so that a frame's bits do not depend on which other frames the run holds: any
  // frame ranges reconstructed apart and joined equal one run (issue 5's scale-out). Marching, they
  // do when the ranges hold whole keyframe cells.
  const bool marching = init.empty() || options.init_as_candidate;
  std::vector<Task> tasks;
  if (marching) {
    tasks = make_tasks(header, is_anchor, needs_solve);
  } else {
    for (std::size_t f = 0; f < n; ++f)
      if (needs_solve[f]) tasks.emplace_back().members.push_back({f, 0});
  }
  if (marching)
    for (const Task& task : tasks)
      if (!task.anchor && !task.members.empty())
        throw_bad_input(spline.name(),
                        init.empty() ? "no keyframe carries positions to start from: pass --init"
                                     : "no keyframe carries positions to march from: the init "
                                       "shells can only be starts (--init-as start)");
  // Step 4: the shared pattern and its analysis, then the tasks in parallel. The BLAS runs on
  // one thread inside each task, so that results do not depend on the thread count.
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
  // Worker threads take tasks in order; each task's frames depend only on the task.
  const auto cores = static_cast<std::size_t>(omp_get_max_threads());
  const std::size_t thread_count = std::max<std::size_t>(
      1,
      std::min({cores, options.frames_at_once > 0 ? options.frames_at_once : cores, tasks.size()}));
  summary.threads = thread_count;
  std::atomic<std::size_t> next_task{0};
  std::atomic<std::size_t> keyframe_factorizations{0};
  std::vector<std::unique_ptr<KeyframePreconditioner>> keyframe_preconditioners(n);
  if (options.solver.linear_solver != LinearSolver::direct && marching) {
    std::vector<std::size_t> users(n, 0);
    for (const Task& task : tasks)
      if (task.anchor) ++users[*task.anchor];
    for (std::size_t f = 0; f < n; ++f)
      if (users[f] > 0)
        keyframe_preconditioners[f] = std::make_unique<KeyframePreconditioner>(users[f]);
  }
  // The first failure, and the frames solved so far (for the left sides that wait for their
  // right sides' frames; a failure ends the waits).
  std::exception_ptr failure;
  std::vector<bool> frame_done(n);
  std::mutex progress_mutex;
  std::condition_variable progress_changed;
  const auto wait_for = [&](std::size_t f) {
    const ScopedIdleCores waiting(1);
    std::unique_lock<std::mutex> lock(progress_mutex);
    progress_changed.wait(lock, [&] { return frame_done[f] || failure; });
    return static_cast<bool>(frame_done[f]);
  };
  const auto work = [&] {
    try {
      ShellReconstructor worker(pattern, options.solver, opencl::Runtime::instance());
      for (std::size_t k = next_task++; k < tasks.size(); k = next_task++) {
        const Task& task = tasks[k];
        // The task keeps the factorization its last frame left, starting from the keyframe's.
        std::shared_ptr<const Preconditioner> preconditioner;
        if (task.anchor && keyframe_preconditioners[*task.anchor])
          preconditioner = keyframe_preconditioners[*task.anchor]->take([&] {
            ++keyframe_factorizations;
            return worker.make_preconditioner(targets_of(*task.anchor),
                                              frames[*task.anchor].positions);
          });
        // The task's solved shells so far, the keyframe first: (offset, frame).
        std::vector<std::pair<std::int64_t, std::size_t>> solved;
        if (task.anchor) solved.push_back({0, *task.anchor});
        const FrameSolveReport* last_report = nullptr;
        std::size_t right_side_taken = 0;
        for (const Task::Member& member : task.members) {
          const std::size_t f = member.frame;
          if (task.right_side) {
            const std::vector<Task::Member>& right = tasks[*task.right_side].members;
            for (; right_side_taken < right.size() &&
                   right[right_side_taken].offset <= -member.offset;
                 ++right_side_taken) {
              if (!wait_for(right[right_side_taken].frame)) return;
              solved.push_back({right[right_side_taken].offset, right[right_side_taken].frame});
            }
          }
          FrameOutcome& outcome = summary.frames[f];
          // The initial guess: --init, else the polynomials through the nearest solved shells
          // (order 0, the nearest itself, up to options.extrapolation), whichever shell has the
          // lowest energy: extrapolating from a poorly reconstructed frame can make things much
          // worse. A candidate init shell competes with them (and wins ties).
          const std::vector<double> guess = [&] {
            if (!marching) return init[f];
            // The solved shells nearest to this frame, nearest first (ties: the earlier solved).
            std::vector<std::pair<std::int64_t, std::size_t>> nearest = solved;
            std::stable_sort(nearest.begin(), nearest.end(), [&](const auto& a, const auto& b) {
              return std::abs(a.first - member.offset) < std::abs(b.first - member.offset);
            });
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
            const std::vector<double>& closest = results[nearest.front().second];
            // A shell computed from others keeps the fixed vertices where they are.
            const auto consider_derived = [&](std::vector<double> shell, StartShell source) {
              for (const std::uint32_t v : pattern.fixed)
                for (std::size_t c = 0; c < 3; ++c) shell[3 * v + c] = closest[3 * v + c];
              consider(std::move(shell), source);
            };
            if (!init.empty()) consider(init[f], StartShell::init);
            consider(closest, StartShell::nearest);
            // The init shell moved by the correction the nearest solved frame needed: where the
            // init shells err smoothly in time (a prolongation's details), that error carries
            // over.
            const auto solved_frame = std::find_if(
                nearest.begin(), nearest.end(),
                [&](const auto& x) { return !task.anchor || x.second != *task.anchor; });
            if (!init.empty() && solved_frame != nearest.end()) {
              const std::vector<double>& before = init[solved_frame->second];
              const std::vector<double>& after = results[solved_frame->second];
              std::vector<double> corrected(init[f].size());
              for (std::size_t i = 0; i < corrected.size(); ++i)
                corrected[i] = init[f][i] + (after[i] - before[i]);
              consider_derived(std::move(corrected), StartShell::corrected_init);
            }
            const std::size_t highest =
                std::min<std::size_t>(nearest.size() - 1, options.extrapolation);
            for (std::size_t order = 1; order <= highest; ++order) {
              std::vector<std::int64_t> nodes;
              for (std::size_t i = 0; i <= order; ++i) nodes.push_back(nearest[i].first);
              const std::vector<double> w = lagrange_weights(nodes, member.offset);
              std::vector<double> extrapolated(closest.size(), 0.0);
              for (std::size_t i = 0; i <= order; ++i) {
                const std::vector<double>& shell = results[nearest[i].second];
                for (std::size_t c = 0; c < extrapolated.size(); ++c)
                  extrapolated[c] += w[i] * shell[c];
              }
              const StartShell sources[] = {StartShell::linear, StartShell::quadratic,
                                            StartShell::cubic};
              consider_derived(std::move(extrapolated), sources[order - 1]);
            }
            return best;
          }();
          std::vector<double> result = guess;
          const bool refresh = last_report && last_report->cg_iterations >
                                                  options.solver.refresh_budget *
                                                      pattern.factorization_cost_in_solves() *
                                                      last_report->iterations;
          if (options.on_step)
            worker.trace_steps(
                [&, f](const ReconstructionStep& step) { options.on_step(f, step); });
          outcome.report = worker.solve(targets_of(f), result, preconditioner, refresh);
          last_report = &outcome.report;
          check_faces(topology, result, guess, outcome);
          results[f] = std::move(result);
          solved.push_back({member.offset, f});
          {
            const std::lock_guard<std::mutex> lock(progress_mutex);
            frame_done[f] = true;
          }
          progress_changed.notify_all();
        }
      }
    } catch (...) {
      {
        const std::lock_guard<std::mutex> lock(progress_mutex);
        if (!failure) failure = std::current_exception();
        next_task = tasks.size();
      }
      progress_changed.notify_all();
    }
  };
  {
    const solve::ScopedSingleThreadedLibraries serial_libraries;
    // The cores beyond the threads are lent for the whole run, and each thread's own once it
    // has run out of tasks (to the solves of the threads still working).
    const ScopedIdleCores spare(static_cast<int>(cores) - static_cast<int>(thread_count));
    const auto work_then_lend = [&] {
      work();
      lend_cores(1);
    };
    std::vector<std::thread> threads;
    for (std::size_t i = 1; i < thread_count; ++i)
      threads.emplace_back([&] {
        run_parallel_for_serially();
        work_then_lend();
      });
    work_then_lend();
    for (std::thread& thread : threads) thread.join();
    withdraw_cores(static_cast<int>(thread_count));
  }
  if (failure) std::rethrow_exception(failure);
  summary.keyframe_factorizations = keyframe_factorizations;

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
