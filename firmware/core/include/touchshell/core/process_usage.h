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
  // malloc's own count: what the program holds, and what malloc keeps resident beyond that
  // without giving it back (fragmentation shows here). From jemalloc's statistics where the
  // program links it (the daemon does), else from glibc's mallinfo2.
  std::string_view allocator;  // "jemalloc" or "glibc"
  double heap_in_use_mb = 0;
  double heap_free_mb = 0;
};

// VmRSS, RssAnon, RssFile and Threads from the text of /proc/PID/status; an error names
// what is missing. Pure.
Result<ProcessUsage> parse_proc_status(std::string_view text);

// This process's, from /proc/self and malloc.
Result<ProcessUsage> process_usage();

// Gives back to the system the memory malloc holds free in every arena: after a big table is
// replaced, malloc keeps the freed pages otherwise (glibc for good, jemalloc for some
// seconds). glibc: malloc_trim; jemalloc: a purge of every arena.
void return_free_memory();

}  // namespace touchshell
