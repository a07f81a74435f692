// SPDX-License-Identifier: BSD-3-Clause
// Large blocks MRPT asks for, refused before they are allocated (fuzz_common.h,
// refuseLargeMrptAllocations). MRPT's deserializers size containers from counts in the file:
// a corrupt count asks for up to hundreds of gigabytes, which MRPT then fills, and libFuzzer
// would stop at the first as an out-of-memory finding. This file replaces the allocation
// functions those requests go through (operator new and new[]; aligned_alloc for MRPT's
// aligned_allocator_cpp11) in the fuzz programs: a request above the limit whose first
// caller outside this program and libstdc++ is an MRPT library gets std::bad_alloc, the
// rest goes to the next definition (the sanitizer runtime's, which must be loaded before
// this program's libraries: scripts/fuzz.sh preloads it).
#include <dlfcn.h>
#include <execinfo.h>

#include <atomic>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>

#include "fuzz_common.h"

namespace
{
std::atomic<std::size_t> gLimit{0};
thread_local bool tChecking = false;

template <class F>
F nextDefinition(const char* name)
{
  void* f = dlsym(RTLD_NEXT, name);
  if (!f)
  {
    std::fprintf(stderr, "alloc_limit: no %s after this program\n", name);
    std::abort();
  }
  return reinterpret_cast<F>(f);
}

/** Whether the first caller outside this program (its frames on top: this check and the
 *  allocation function) and libstdc++ is an MRPT library. */
bool calledForMrpt()
{
  void* frames[32];
  const int n = backtrace(frames, 32);
  Dl_info self{};
  dladdr(reinterpret_cast<void*>(&calledForMrpt), &self);
  const auto inSelf = [&](int k)
  {
    Dl_info d{};
    return dladdr(frames[k], &d) && d.dli_fname && self.dli_fname &&
           std::strcmp(d.dli_fname, self.dli_fname) == 0;
  };
  int i = 0;
  while (i < n && !inSelf(i)) ++i;  // backtrace's own frames (a sanitizer intercepts it)
  while (i < n && inSelf(i)) ++i;
  for (; i < n; ++i)
  {
    Dl_info d{};
    if (!dladdr(frames[i], &d) || !d.dli_fname) return false;
    if (std::strstr(d.dli_fname, "libstdc++")) continue;
    return std::strstr(d.dli_fname, "libmrpt-") != nullptr;
  }
  return false;
}

bool refuse(std::size_t size)
{
  const std::size_t limit = gLimit.load(std::memory_order_relaxed);
  if (!limit || size <= limit || tChecking) return false;
  tChecking = true;  // backtrace and dladdr may allocate
  const bool mrpt = calledForMrpt();
  tChecking = false;
  return mrpt;
}
}  // namespace

void hmcl::fuzz::refuseLargeMrptAllocations(std::size_t limit)
{
  void* f[2];
  backtrace(f, 2);  // loads the unwinder now, not inside an allocation
  gLimit = limit;
}

void* operator new(std::size_t size)
{
  static const auto next = nextDefinition<void* (*)(std::size_t)>("_Znwm");
  if (refuse(size)) throw std::bad_alloc();
  return next(size);
}

void* operator new[](std::size_t size)
{
  static const auto next = nextDefinition<void* (*)(std::size_t)>("_Znam");
  if (refuse(size)) throw std::bad_alloc();
  return next(size);
}

// aligned_alloc under another C++ name: the C library declares it noexcept, and a refusal
// throws (through MRPT's aligned_malloc, which has nothing to unwind, to the allocator that
// called it)
extern "C" void* hmclAlignedAlloc(std::size_t alignment, std::size_t size) __asm__("aligned_alloc");
void* hmclAlignedAlloc(std::size_t alignment, std::size_t size)
{
  static const auto next = nextDefinition<void* (*)(std::size_t, std::size_t)>("aligned_alloc");
  if (refuse(size)) throw std::bad_alloc();
  return next(alignment, size);
}
