#pragma once
// What this process holds of the machine: resident memory, threads, open files. The status
// reports it, so that a leak shows on a running box (and the soak samples it).

#include <string_view>

#include "touchshell/core/result.h"

namespace touchshell {

struct ProcessUsage {
  double resident_mb = 0;  // VmRSS
  int threads = 0;
  int open_files = 0;      // file descriptors
};

// VmRSS and Threads from the text of /proc/PID/status; an error names what is missing. Pure.
Result<ProcessUsage> parse_proc_status(std::string_view text);

// This process's, from /proc/self.
Result<ProcessUsage> process_usage();

}  // namespace touchshell
