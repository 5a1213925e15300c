#pragma once
// What this process holds of the machine: resident memory, threads, open files. The status
// reports it, so that a leak shows on a running box (and the soak samples it).

#include <string_view>

#include "touchshell/core/result.h"

namespace touchshell {

struct ProcessUsage {
  double resident_mb = 0;       // VmRSS: the two below, and shared memory
  double resident_anon_mb = 0;  // RssAnon: the heap, stacks, the GPU driver's buffers
  double resident_file_mb = 0;  // RssFile: mapped files, most of it the libraries' code
  int threads = 0;
  int open_files = 0;           // file descriptors
  // malloc's own count (mallinfo2): what the program holds, and what malloc keeps free
  // without giving it back (fragmentation shows here).
  double heap_in_use_mb = 0;
  double heap_free_mb = 0;
};

// VmRSS, RssAnon, RssFile and Threads from the text of /proc/PID/status; an error names
// what is missing. Pure.
Result<ProcessUsage> parse_proc_status(std::string_view text);

// This process's, from /proc/self and malloc.
Result<ProcessUsage> process_usage();

// Gives back to the system the memory malloc holds free in every arena (malloc_trim): after
// a big table is replaced, glibc keeps the freed pages of a thread's arena otherwise.
void return_free_memory();

}  // namespace touchshell
