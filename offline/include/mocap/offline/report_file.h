// Writing a tool's report (JSON) so that a failed or interrupted write never leaves a file that
// looks complete: the text goes to PATH.partial, which is renamed onto PATH once it is all written.
#pragma once

#include <string>

namespace mocap::offline {

/// Writes `text` to `path` through `path`.partial and rename(2). Throws sim::Error naming `path`
/// when it cannot write or rename; the partial file is removed then.
void write_report_file(const std::string& path, const std::string& text);

/// Checks, before a long run, that write_report_file can write `path` later (a probe of
/// `path`.partial, removed again). Throws sim::Error "PATH: cannot write WHAT here".
void require_writable_report(const std::string& path, const std::string& what);

}  // namespace mocap::offline
