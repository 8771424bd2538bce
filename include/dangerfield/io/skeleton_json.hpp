// The skeleton stream format (docs/skeleton_stream.md): one JSON object per
// frame, one UDP datagram per frame on the network and one line per frame in
// a recording (JSON lines). Setup/offline code: allocates and throws.
#pragma once

#include <string>
#include <vector>

#include "dangerfield/io/config_error.hpp"
#include "dangerfield/person.hpp"

namespace dangerfield::io {

/// The layout of a name: "nite15" or "azure_kinect32"; throws ConfigError.
SkeletonLayout skeleton_layout(const std::string& name, const std::string& source = "",
                               int line = 0);

/// One frame as a single line of JSON (no newline). Positions to 1 mm,
/// confidences to 2 significant digits; joints with confidence 0 are left out.
std::string skeleton_json(const Skeleton& frame, const SkeletonLayout& layout);

/// Parses one frame of `layout`. Throws ConfigError(source, line, key, what
/// was expected) for malformed JSON, unknown keys or joints, another layout,
/// non-finite or out-of-range values. Joints not in the frame get confidence 0.
Skeleton parse_skeleton_json(const std::string& text, const SkeletonLayout& layout,
                             const std::string& source, int line);

/// Parses a frame of either form: a one-person frame (as
/// parse_skeleton_json(); "person": -1 is "nobody in view", an empty full
/// list) or a full list {"t", "frame", "layout", "bodies": [{"person",
/// "joints"}, ...]} of at most max_bodies people with distinct ids >= 0.
/// Throws ConfigError like parse_skeleton_json (keys "bodies[i].joints.NAME").
TrackerFrame parse_tracker_frame(const std::string& text, const SkeletonLayout& layout,
                                 const std::string& source, int line, int max_bodies);

/// A full list as one line of JSON (no newline), each body as skeleton_json().
std::string tracker_frame_json(const TrackerFrame& frame, const SkeletonLayout& layout);

/// A frame in its own form: a one-person frame as skeleton_json() ("person":
/// -1 for an empty full list), any other full list as tracker_frame_json().
std::string tracker_frame_line(const TrackerFrame& frame, const SkeletonLayout& layout);

/// A recording of one-person frames, one or several people's: every
/// non-blank line a frame, each person's times strictly increasing; returned
/// in capture order (a stable sort: people's trackers may interleave).
std::vector<Skeleton> read_skeleton_file(const std::string& path, const SkeletonLayout& layout);

/// A recording in either form of the stream, lines of one-person frames and
/// full lists (`bodies`, which say who left) mixed: each person's times, and
/// the full lists' times, strictly increasing; returned in capture order (a
/// stable sort). People in view at once are counted as a cell's tracks
/// count them (a one-person frame adds its person, a full list is everyone):
/// more than max_people at any line is refused, naming the line and the key
/// to change (`max_people_key`).
std::vector<TrackerFrame> read_tracker_file(const std::string& path, const SkeletonLayout& layout,
                                            int max_people,
                                            const std::string& max_people_key = "max_people");

}  // namespace dangerfield::io
