#include "stack/frame_pipeline.h"

#include <condition_variable>
#include <deque>
#include <exception>
#include <map>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "common/parallel.h"

namespace shellspline::stack {
namespace {

using FramePointer = std::unique_ptr<Frame>;

/// What the reading, transforming and writing threads share, under one mutex.
struct Pipeline {
  static constexpr std::size_t read_ahead = 2;

  std::mutex mutex;
  std::condition_variable changed;
  std::deque<FramePointer> read_frames;      ///< verified input frames, in stack order
  bool input_done = false;                   ///< the reader has verified the end record
  std::size_t next_handed = 0;               ///< index of the next input frame for a worker
  std::size_t next_written = 0;              ///< index of the next frame to write
  std::size_t in_flight_limit = 0;           ///< frames handed out but not yet written, at most
  std::map<std::size_t, FramePointer> done;  ///< transformed frames waiting for their turn
  std::vector<FramePointer> spare_inputs, spare_outputs;
  bool failed = false;
  std::exception_ptr error;

  /// A spare frame from `pool` or a new one. \pre mutex held
  static FramePointer take(std::vector<FramePointer>& pool) {
    if (pool.empty()) return std::make_unique<Frame>();
    FramePointer frame = std::move(pool.back());
    pool.pop_back();
    return frame;
  }

  /// Records the current exception (the first one wins) and wakes every thread.
  void fail() {
    const std::lock_guard<std::mutex> lock(mutex);
    if (!failed) error = std::current_exception();
    failed = true;
    changed.notify_all();
  }
};

void read_stage(Pipeline& pipeline, Reader& reader) {
  for (;;) {
    FramePointer frame;
    {
      const std::lock_guard<std::mutex> lock(pipeline.mutex);
      frame = Pipeline::take(pipeline.spare_inputs);
    }
    const bool more = reader.next(*frame);
    std::unique_lock<std::mutex> lock(pipeline.mutex);
    pipeline.changed.wait(lock, [&] {
      return pipeline.failed || pipeline.read_frames.size() < Pipeline::read_ahead;
    });
    if (pipeline.failed) return;
    if (more) {
      pipeline.read_frames.push_back(std::move(frame));
    } else {
      pipeline.input_done = true;
    }
    pipeline.changed.notify_all();
    if (!more) return;
  }
}

void transform_stage(Pipeline& pipeline, const FrameTransform& transform) {
  for (;;) {
    FramePointer in, out;
    std::size_t index = 0;
    {
      std::unique_lock<std::mutex> lock(pipeline.mutex);
      pipeline.changed.wait(lock, [&] {
        const bool room = pipeline.next_handed - pipeline.next_written < pipeline.in_flight_limit;
        return pipeline.failed || (!pipeline.read_frames.empty() && room) ||
               (pipeline.read_frames.empty() && pipeline.input_done);
      });
      if (pipeline.failed || pipeline.read_frames.empty()) return;
      in = std::move(pipeline.read_frames.front());
      pipeline.read_frames.pop_front();
      index = pipeline.next_handed++;
      out = Pipeline::take(pipeline.spare_outputs);
      pipeline.changed.notify_all();
    }
    transform(index, *in, *out);
    const std::lock_guard<std::mutex> lock(pipeline.mutex);
    pipeline.done.emplace(index, std::move(out));
    pipeline.spare_inputs.push_back(std::move(in));
    pipeline.changed.notify_all();
  }
}

void write_stage(Pipeline& pipeline, Writer& writer, const OrderedStep& ordered) {
  for (;;) {
    FramePointer frame;
    std::size_t index = 0;
    {
      std::unique_lock<std::mutex> lock(pipeline.mutex);
      const auto all_written = [&] {
        return pipeline.input_done && pipeline.read_frames.empty() &&
               pipeline.next_written == pipeline.next_handed;
      };
      pipeline.changed.wait(lock, [&] {
        return pipeline.failed || pipeline.done.count(pipeline.next_written) > 0 || all_written();
      });
      if (pipeline.failed || pipeline.done.count(pipeline.next_written) == 0) return;
      index = pipeline.next_written;
      const auto found = pipeline.done.find(index);
      frame = std::move(found->second);
      pipeline.done.erase(found);
    }
    if (ordered) ordered(index, *frame);
    writer.write(*frame);
    const std::lock_guard<std::mutex> lock(pipeline.mutex);
    pipeline.spare_outputs.push_back(std::move(frame));
    ++pipeline.next_written;
    pipeline.changed.notify_all();
  }
}

/// Runs `stage`, turning an exception into a pipeline failure.
template <typename Stage>
void guarded(Pipeline& pipeline, const Stage& stage) {
  try {
    stage();
  } catch (...) {
    pipeline.fail();
  }
}

}  // namespace

void transform_frames(Reader& reader, Writer& writer, const FrameTransform& transform,
                      const PipelineOptions& options) {
  Pipeline pipeline;
  const std::size_t workers = std::max<std::size_t>(1, options.workers);
  pipeline.in_flight_limit = workers + 2;
  std::vector<std::thread> threads;
  threads.emplace_back([&] { guarded(pipeline, [&] { read_stage(pipeline, reader); }); });
  threads.emplace_back([&] {
    run_parallel_for_serially();
    guarded(pipeline, [&] { write_stage(pipeline, writer, options.ordered); });
  });
  for (std::size_t w = 0; w < workers; ++w)
    threads.emplace_back([&] {
      run_parallel_for_serially();
      guarded(pipeline, [&] { transform_stage(pipeline, transform); });
    });
  for (std::thread& thread : threads) thread.join();
  if (pipeline.error) std::rethrow_exception(pipeline.error);
}

}  // namespace shellspline::stack
