#pragma once
/// @file atomic_file.h
/// Atomic file replacement: write a temporary file in the target's folder, fsync it, rename it over the
/// target, fsync the folder. A crash or a failed write never leaves a half-written target behind.
#include <string>
#include <string_view>

namespace crownlink {

/// Replaces `path` with `contents` atomically.
/// @throws IoError (with the OS reason) when any step fails; the old file at `path` is then intact and no
///         temporary file is left behind.
void write_file_atomically(const std::string& path, std::string_view contents);

/// Reads a whole file. @throws InputError when it is missing or unreadable (the message names the path).
std::string read_file(const std::string& path);

}  // namespace crownlink
