#pragma once
// Where crownlink-cli's commands write (--out, --report, --session, --plot, --json): checked before the
// command's work, which can take minutes, so that a mistyped path costs nothing and writes nothing.
#include <string>

namespace crownlink::cli {

/// `folder` is a folder that can be written in, or can be made: the first part of it that exists must be
/// a writable folder. Nothing is created. `option` is what the message names ("--out DIR"), `instead`
/// what to choose instead ("output folder"). @throws InputError
void check_output_folder(const std::string& folder, const std::string& option, const std::string& instead);

/// `path` is a file that can be written: not a folder, and its folder passes check_output_folder.
/// `option` is the option's name ("--report"), `example` a file name to suggest when `path` is a folder.
/// @throws InputError
void check_output_file(const std::string& path, const std::string& option, const char* example,
                       const std::string& instead);

/// Makes the folder `path` goes into; a failure is left to the write, which says why.
void make_parent_folder(const std::string& path);

}  // namespace crownlink::cli
