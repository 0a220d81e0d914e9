#include "stack/edit.h"

#include <algorithm>
#include <limits>
#include <memory>

#include "common/error.h"
#include "stack/frame_stack.h"

namespace shellspline::stack {
namespace {

void append_missing(std::vector<std::string>& to, const std::vector<std::string>& from) {
  for (const std::string& line : from)
    if (std::find(to.begin(), to.end(), line) == to.end()) to.push_back(line);
}

std::int64_t parse_bound(const std::string& text, const std::string& whole) {
  const bool negative = !text.empty() && text[0] == '-';
  const std::string digits = negative ? text.substr(1) : text;
  if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos ||
      digits.size() > 18)
    throw Error(ExitCode::usage, "selection", "'" + whole + "' is not a range like 3:7");
  const std::int64_t value = std::stoll(digits);
  return negative ? -value : value;
}

}  // namespace

void concatenate(const std::vector<std::string>& input_paths, OutputStream& output) {
  if (input_paths.empty()) throw Error(ExitCode::usage, "cat", "no input stacks given");
  std::vector<std::unique_ptr<Reader>> readers;
  for (const std::string& path : input_paths) readers.push_back(std::make_unique<Reader>(path));

  // Step 1: the joined header; every input must describe the same mesh and parameters.
  Header joined = readers[0]->header();
  for (std::size_t r = 1; r < readers.size(); ++r) {
    const Header& next = readers[r]->header();
    const std::string& name = readers[r]->name();
    const std::string& first_name = readers[0]->name();
    if (next.kind != joined.kind)
      throw_bad_input(name, "kind '" + to_string(next.kind) + "' differs from " + first_name +
                                "'s '" + to_string(joined.kind) + "'");
    if (next.vertex_count != joined.vertex_count || next.faces != joined.faces)
      throw_bad_input(name, "the connectivity differs from " + first_name + "'s");
    if (next.fixed != joined.fixed)
      throw_bad_input(name, "the fixed vertices differ from " + first_name + "'s");
    if (next.period != joined.period)
      throw_bad_input(name, "the period differs from " + first_name + "'s");
    if (next.params != joined.params)
      throw_bad_input(name, "the parameters differ from " + first_name + "'s");
    if (!joined.frames.empty() && !next.frames.empty() &&
        next.frames.front().time <= joined.frames.back().time)
      throw_bad_input(name, "its first frame time " + std::to_string(next.frames.front().time) +
                                " is not after the previous stacks' last time " +
                                std::to_string(joined.frames.back().time));
    joined.frames.insert(joined.frames.end(), next.frames.begin(), next.frames.end());
    append_missing(joined.stages, next.stages);
    append_missing(joined.extra, next.extra);
  }

  // Step 2: stream every input's frames.
  Writer writer(output, joined);
  Frame frame;
  for (const auto& reader : readers)
    while (reader->next(frame)) writer.write(frame);
  writer.finish();
}

bool Selection::contains(std::size_t index, std::int64_t time, bool key) const {
  if (keys_only && !key) return false;
  if (ranges.empty()) return true;
  const std::int64_t value = by_time ? time : static_cast<std::int64_t>(index);
  return std::any_of(ranges.begin(), ranges.end(), [&](const Range& range) {
    return range.first <= value && value <= range.last;
  });
}

Selection parse_selection(const std::string& text) {
  Selection selection;
  std::size_t begin = 0;
  while (begin <= text.size()) {
    const std::size_t comma = std::min(text.find(',', begin), text.size());
    const std::string part = text.substr(begin, comma - begin);
    const std::size_t colon = part.find(':');
    Selection::Range range{};
    if (colon == std::string::npos) {
      range.first = range.last = parse_bound(part, text);
    } else {
      const std::string first = part.substr(0, colon);
      const std::string last = part.substr(colon + 1);
      range.first =
          first.empty() ? std::numeric_limits<std::int64_t>::min() : parse_bound(first, text);
      range.last =
          last.empty() ? std::numeric_limits<std::int64_t>::max() : parse_bound(last, text);
      if (range.first > range.last)
        throw Error(ExitCode::usage, "selection", "'" + part + "' is an empty range");
    }
    selection.ranges.push_back(range);
    begin = comma + 1;
  }
  return selection;
}

void select(const std::string& input_path, const Selection& selection, OutputStream& output) {
  Reader reader(input_path);
  Header header = reader.header();
  std::vector<char> keep(header.frames.size());
  header.frames.clear();
  for (std::size_t i = 0; i < keep.size(); ++i) {
    const FrameTime& frame = reader.header().frames[i];
    keep[i] = selection.contains(i, frame.time, frame.key);
    if (keep[i]) header.frames.push_back(frame);
  }
  Writer writer(output, header);
  Frame frame;
  while (reader.next(frame))
    if (keep[reader.frames_read() - 1]) writer.write(frame);
  writer.finish();
}

}  // namespace shellspline::stack
