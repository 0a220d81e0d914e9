#include "stack/frame_pipeline.h"

#include <algorithm>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include "common/parallel.h"

namespace shellspline::stack {
namespace {

/// What the frame threads share. Reading, transforming and writing are each guarded on their
/// own: a thread reads under `read_mutex` (the reader is sequential), transforms while holding
/// one of the `workers` transform slots, and writes when `next_written` reaches its frame.
struct Pipeline {
  std::mutex read_mutex;
  std::size_t next_read = 0;  ///< index of the next input frame; under read_mutex
  bool input_done = false;    ///< the reader has verified the end record; under read_mutex

  std::mutex mutex;  ///< guards everything below
  std::condition_variable changed;
  std::size_t free_transform_slots = 0;
  std::size_t next_written = 0;  ///< index of the next frame to write
  bool failed = false;
  std::exception_ptr error;

  /// Records the current exception (the first one wins) and wakes every thread.
  void fail() {
    const std::lock_guard<std::mutex> lock(mutex);
    if (!failed) error = std::current_exception();
    failed = true;
    changed.notify_all();
  }

  /// Waits until `ready()` or a failure, under `mutex`; false on failure.
  template <typename Ready>
  bool wait_for(std::unique_lock<std::mutex>& lock, const Ready& ready) {
    changed.wait(lock, [&] { return failed || ready(); });
    return !failed;
  }
};

/// One frame thread: reads the next frame, transforms it and writes it in its turn, until the
/// input ends or some thread fails. `in` and `out` are this thread's frames, reused.
void run_frames(Pipeline& pipeline, Reader& reader, Writer& writer, const FrameTransform& transform,
                const OrderedStep& ordered) {
  Frame in, out;
  for (;;) {
    // Step 1: the next input frame.
    std::size_t index = 0;
    {
      const std::lock_guard<std::mutex> lock(pipeline.read_mutex);
      {
        const std::lock_guard<std::mutex> state(pipeline.mutex);
        if (pipeline.failed) return;
      }
      if (pipeline.input_done) return;
      // A read that fails leaves the reader mid-record: the failure is recorded before the
      // read lock is released, or the next thread would read on and report garbage instead.
      bool more = false;
      try {
        more = reader.next(in);
      } catch (...) {
        pipeline.fail();
        return;
      }
      if (!more) {
        pipeline.input_done = true;
        return;
      }
      index = pipeline.next_read++;
    }

    // Step 2: transform it in one of the slots.
    {
      std::unique_lock<std::mutex> lock(pipeline.mutex);
      if (!pipeline.wait_for(lock, [&] { return pipeline.free_transform_slots > 0; })) return;
      --pipeline.free_transform_slots;
    }
    try {
      transform(index, in, out);
    } catch (...) {
      const std::lock_guard<std::mutex> lock(pipeline.mutex);
      ++pipeline.free_transform_slots;
      throw;
    }
    {
      const std::lock_guard<std::mutex> lock(pipeline.mutex);
      ++pipeline.free_transform_slots;
      pipeline.changed.notify_all();
    }

    // Step 3: write it once every earlier frame is written. Only the thread whose turn it is
    // passes the wait, so the writer is used by one thread at a time, in stack order.
    {
      std::unique_lock<std::mutex> lock(pipeline.mutex);
      if (!pipeline.wait_for(lock, [&] { return pipeline.next_written == index; })) return;
    }
    if (ordered) ordered(index, out);
    writer.write(out);
    const std::lock_guard<std::mutex> lock(pipeline.mutex);
    ++pipeline.next_written;
    pipeline.changed.notify_all();
  }
}

}  // namespace

void transform_frames(Reader& reader, Writer& writer, const FrameTransform& transform,
                      const PipelineOptions& options) {
  Pipeline pipeline;
  const std::size_t workers = std::max<std::size_t>(1, options.workers);
  pipeline.free_transform_slots = workers;
  // At least two threads, so that one reads or writes while another transforms.
  const std::size_t thread_count = std::max<std::size_t>(2, workers);
  std::vector<std::thread> threads;
  for (std::size_t t = 0; t < thread_count; ++t)
    threads.emplace_back([&] {
      run_parallel_for_serially();
      try {
        run_frames(pipeline, reader, writer, transform, options.ordered);
      } catch (...) {
        pipeline.fail();
      }
    });
  for (std::thread& thread : threads) thread.join();
  if (pipeline.error) std::rethrow_exception(pipeline.error);
}

}  // namespace shellspline::stack
